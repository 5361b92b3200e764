"""How much work the pair pass's neighbour search does: candidates examined against neighbours
found per particle, for air and flames, on a simulation's current state. Used by
`step_throughput.py` (its `--no-diagnose` skips it)."""

from __future__ import annotations


def neighbour_stats(sim) -> dict:
    """Candidates examined vs neighbours found by the pair pass's cell loops, on the current
    state (re-binned here; not part of any timing)."""
    import math

    import numpy as np
    from numba import njit, prange

    from kazakami.neighbors import bin_particles, cell_coord
    from kazakami.particles import FLAME, WALL
    from kazakami.simulation import SMALL_RADIUS_FACTOR

    @njit(parallel=True)
    def count(pos, radius, kind, pending, n, origin, h, dims, start, H, cdims, cstart,
              r_small_max, r_large_max, has_large, out):
        for i in prange(n):
            if kind[i] == WALL or pending[i]:
                continue
            ri = radius[i]
            cand_f = 0
            cand_c = 0
            nb = 0
            ranges = 0
            grids = 2 if has_large else 1
            for g in range(grids):
                if g == 0:
                    gh, gd, gs = h, dims, start
                    reach = int(math.ceil((ri + r_small_max) / h))
                else:
                    gh, gd, gs = H, cdims, cstart
                    reach = int(math.ceil((ri + r_large_max) / H))
                cx = cell_coord(pos[i, 0], origin[0], gh, gd[0])
                cy = cell_coord(pos[i, 1], origin[1], gh, gd[1])
                cz = cell_coord(pos[i, 2], origin[2], gh, gd[2])
                for ax in range(max(cx - reach, 0), min(cx + reach, gd[0] - 1) + 1):
                    for ay in range(max(cy - reach, 0), min(cy + reach, gd[1] - 1) + 1):
                        row = (ax * gd[1] + ay) * gd[2]
                        c0 = row + max(cz - reach, 0)
                        c1 = row + min(cz + reach, gd[2] - 1)
                        ranges += 1
                        for j in range(gs[c0], gs[c1 + 1]):
                            if j == i:
                                continue
                            if g == 0:
                                cand_f += 1
                            else:
                                cand_c += 1
                            dx = pos[i, 0] - pos[j, 0]
                            dy = pos[i, 1] - pos[j, 1]
                            dz = pos[i, 2] - pos[j, 2]
                            R = ri + radius[j]
                            if dx * dx + dy * dy + dz * dz < R * R:
                                nb += 1
            out[i, 0] = cand_f
            out[i, 1] = cand_c
            out[i, 2] = nb
            out[i, 3] = ranges

    p = sim.particles
    grid = bin_particles(p, sim.box, SMALL_RADIUS_FACTOR * sim.r_air)
    n = p.n
    out = np.zeros((n, 4), np.int64)
    count(p.position, p.radius, p.kind, p.pending, n, grid.origin, grid.h, grid.dims,
          grid.start, grid.H, grid.cdims, grid.cstart, grid.r_small_max, grid.r_large_max,
          grid.has_large, out)
    res = {"fine_cell": grid.h, "coarse_cell": grid.H, "r_air": sim.r_air,
           "r_small_max": grid.r_small_max, "r_large_max": grid.r_large_max,
           "n_large": int(grid.cstart[-1] - grid.cstart[0]), "has_large": grid.has_large}
    active = (p.kind != WALL) & ~p.pending
    for label, sel in (("fluid", active), ("air", active & (p.kind != FLAME)),
                       ("flame", active & (p.kind == FLAME))):
        k = int(sel.sum())
        if k == 0:
            continue
        o = out[sel]
        cand = o[:, 0] + o[:, 1]
        res[label] = {
            "count": k,
            "candidates_per_particle": float(cand.mean()),
            "coarse_grid_candidates_per_particle": float(o[:, 1].mean()),
            "neighbours_per_particle": float(o[:, 2].mean()),
            "hit_rate": float(o[:, 2].sum() / max(cand.sum(), 1)),
            "row_ranges_per_particle": float(o[:, 3].mean()),
        }
    return res
