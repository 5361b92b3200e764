"""The pair pass (DESIGN step 4): one parallel kernel over the fluid particles.

For every non-pending fluid particle `i` it sums, over its neighbours `j` (`d < r_i + r_j`) and
the virtual neighbours of the open faces, the terms of `kazakami.physics.terms`:

- `force`: repulsion (eq. 9) plus normalised viscosity (eq. 6), divided by `m_i` (acceleration);
- `tdot`: conduction (eq. 11), fluid neighbours only (walls and virtual ones conduct nothing);
- `density`: number density `rho_i = sum_j w_ij` (virtual neighbours included), for §5;
- `stiffness`: `K_i = sum_j c_int |dw/dd|`, for the stiffness limit of the step (SPEC §3);
- `u_avg`: neighbour-averaged velocity, weights `w_ij`, itself with weight 1 (SPEC §5 (b));
- the total force of the wall neighbours on the gas, for the log's wall impulse (a reduction:
  the integrator adds the wall support's, `kazakami.timestep.integrate`).

Wall and pending inflow particles receive nothing (they are moved by rules, not forces), but they
are neighbours of the fluid like any other particle.

**Open-face support** (§4.5, SPEC §5 [choice, continuity]): a fluid particle at signed distance
`d_b` from an open face sees one virtual neighbour at `min(d_b, 0) - 2 r_i c_dis`, with its own
radius, velocity and temperature. The kernel knows which faces are open, never which rule
a face carries.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..neighbors import CellGrid, cell_coord
from ..particles import WALL
from .terms import (
    conduction,
    open_face_support,
    repulsion,
    viscous_sum,
    weight,
    weight_slope,
)


@njit(inline="always", cache=True)
def _pair_terms(i, pos, vel, temp, mass, radius, kind, pending, origin, h, dims, start, H, cdims,
                cstart, r_small_max, r_large_max, has_large, box, open_face, c_dis, c_int, c_vis,
                c_con, wkind, acc, tdot, density, stiffness, u_avg):
    """The pair terms of particle `i` into its rows of the outputs; returns the force of its wall
    neighbours on it (x, y, z)."""
    if kind[i] == WALL or pending[i]:
        acc[i, 0] = 0.0
        acc[i, 1] = 0.0
        acc[i, 2] = 0.0
        tdot[i] = 0.0
        density[i] = 0.0
        stiffness[i] = 0.0
        u_avg[i, 0] = vel[i, 0]
        u_avg[i, 1] = vel[i, 1]
        u_avg[i, 2] = vel[i, 2]
        return 0.0, 0.0, 0.0
    xi = pos[i, 0]
    yi = pos[i, 1]
    zi = pos[i, 2]
    uix = vel[i, 0]
    uiy = vel[i, 1]
    uiz = vel[i, 2]
    ri = radius[i]
    Ti = temp[i]
    fx = 0.0
    fy = 0.0
    fz = 0.0
    vx = 0.0
    vy = 0.0
    vz = 0.0
    wsum = 0.0
    K = 0.0
    dT = 0.0
    wfx = 0.0  # repulsion and viscous sums of the wall neighbours alone
    wfy = 0.0
    wfz = 0.0
    wvx = 0.0
    wvy = 0.0
    wvz = 0.0
    sx = uix  # neighbour-weighted velocity sums, itself with weight 1
    sy = uiy
    sz = uiz
    grids = 2 if has_large else 1
    for g in range(grids):
        if g == 0:
            gh = h
            gd = dims
            gs = start
            reach = int(math.ceil((ri + r_small_max) / h))
        else:
            gh = H
            gd = cdims
            gs = cstart
            reach = int(math.ceil((ri + r_large_max) / H))
        cx = cell_coord(xi, origin[0], gh, gd[0])
        cy = cell_coord(yi, origin[1], gh, gd[1])
        cz = cell_coord(zi, origin[2], gh, gd[2])
        for ax in range(max(cx - reach, 0), min(cx + reach, gd[0] - 1) + 1):
            for ay in range(max(cy - reach, 0), min(cy + reach, gd[1] - 1) + 1):
                row = (ax * gd[1] + ay) * gd[2]
                c0 = row + max(cz - reach, 0)
                c1 = row + min(cz + reach, gd[2] - 1)
                # cells along z are adjacent in memory: one contiguous row range
                for j in range(gs[c0], gs[c1 + 1]):
                    if j == i:
                        continue
                    dx = xi - pos[j, 0]
                    dy = yi - pos[j, 1]
                    dz = zi - pos[j, 2]
                    R = ri + radius[j]
                    d2 = dx * dx + dy * dy + dz * dz
                    if d2 >= R * R:
                        continue
                    d = math.sqrt(d2)
                    w = weight(d, R, wkind)
                    if d > 0.0:
                        f = repulsion(c_int, w, d) / d
                        fx += f * dx
                        fy += f * dy
                        fz += f * dz
                    vx += viscous_sum(w, vel[j, 0] - uix)
                    vy += viscous_sum(w, vel[j, 1] - uiy)
                    vz += viscous_sum(w, vel[j, 2] - uiz)
                    sx += w * vel[j, 0]
                    sy += w * vel[j, 1]
                    sz += w * vel[j, 2]
                    wsum += w
                    K += c_int * weight_slope(d, R, wkind)
                    if kind[j] != WALL:
                        dT += conduction(c_con, w, temp[j] - Ti)
                    else:
                        if d > 0.0:
                            wfx += f * dx
                            wfy += f * dy
                            wfz += f * dz
                        wvx -= w * uix
                        wvy -= w * uiy
                        wvz -= w * uiz
    # virtual neighbours of the open faces (§4.5): they move with i, so no viscous drag
    vfx, vfy, vfz, vw, vK = open_face_support(pos, i, ri, box, open_face, c_dis, c_int, wkind)
    fx += vfx
    fy += vfy
    fz += vfz
    sx += vw * uix
    sy += vw * uiy
    sz += vw * uiz
    wsum += vw
    K += vK
    inv_m = 1.0 / mass[i]
    if wsum > 0.0:
        fx += c_vis * vx / wsum
        fy += c_vis * vy / wsum
        fz += c_vis * vz / wsum
        wfx += c_vis * wvx / wsum
        wfy += c_vis * wvy / wsum
        wfz += c_vis * wvz / wsum
    acc[i, 0] = fx * inv_m
    acc[i, 1] = fy * inv_m
    acc[i, 2] = fz * inv_m
    tdot[i] = dT
    density[i] = wsum
    stiffness[i] = K
    norm = 1.0 / (1.0 + wsum)
    u_avg[i, 0] = sx * norm
    u_avg[i, 1] = sy * norm
    u_avg[i, 2] = sz * norm
    return wfx, wfy, wfz


# The particles are split into this many blocks of rows, each summing its own wall force, so
# that the total needs no shared accumulator (numba cannot reduce the kernel's loop).
PAIR_BLOCKS = 256


@njit(parallel=True, cache=True)
def _pair_pass(pos, vel, temp, mass, radius, kind, pending, n, origin, h, dims, start, H, cdims,
              cstart, r_small_max, r_large_max, has_large, box, open_face, c_dis, c_int, c_vis,
              c_con, wkind, acc, tdot, density, stiffness, u_avg):
    """Fills the per-particle outputs; returns the walls' total force on the gas (x, y, z)."""
    wall = np.zeros((PAIR_BLOCKS, 3))
    for b in prange(PAIR_BLOCKS):
        for i in range(b * n // PAIR_BLOCKS, (b + 1) * n // PAIR_BLOCKS):
            wx, wy, wz = _pair_terms(
                i, pos, vel, temp, mass, radius, kind, pending, origin, h, dims, start, H,
                cdims, cstart, r_small_max, r_large_max, has_large, box, open_face, c_dis,
                c_int, c_vis, c_con, wkind, acc, tdot, density, stiffness, u_avg)
            wall[b, 0] += wx
            wall[b, 1] += wy
            wall[b, 2] += wz
    return wall[:, 0].sum(), wall[:, 1].sum(), wall[:, 2].sum()


class PairResult:
    """Per-particle outputs of the pair pass, reused between steps (rows [0, n) are valid)."""

    def __init__(self, capacity: int):
        self.resize(capacity)

    def resize(self, capacity: int) -> None:
        self.acc = np.zeros((capacity, 3))
        self.tdot = np.zeros(capacity)
        self.density = np.zeros(capacity)
        self.stiffness = np.zeros(capacity)
        self.u_avg = np.zeros((capacity, 3))
        self.wall_force = (0.0, 0.0, 0.0)  # the walls' total force on the gas (x, y, z)

    @property
    def capacity(self) -> int:
        return len(self.tdot)


def pair_pass(p, grid: CellGrid, box, open_face, c_dis, c_int, c_vis, c_con, wkind,
              out: PairResult | None = None) -> PairResult:
    """Run the pair pass over particles `p` binned in `grid` (see module docstring)."""
    if out is None or out.capacity < p.n:
        out = PairResult(max(p.n, int(1.25 * p.n)))
    out.wall_force = _pair_pass(
        p.position, p.velocity, p.temperature, p.mass, p.radius, p.kind, p.pending, p.n,
        grid.origin, grid.h, grid.dims, grid.start, grid.H, grid.cdims, grid.cstart,
        grid.r_small_max, grid.r_large_max, grid.has_large,
        np.asarray(box, np.float64), np.asarray(open_face, np.bool_),
        float(c_dis), float(c_int), float(c_vis), float(c_con), int(wkind),
        out.acc, out.tdot, out.density, out.stiffness, out.u_avg)
    return out
