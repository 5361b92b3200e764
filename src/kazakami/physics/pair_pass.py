"""The pair pass (DESIGN step 4): parallel kernels over the pairs, then over the particles.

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

**Each pair once.** A pair's weight and force are computed once and added to both rows (with
opposite signs where they are odd), which halves the distance tests and the pair arithmetic.
Rows are in cell order (`kazakami.neighbors`), so a pair within one grid is taken by its lower
row, and a pair of a large row with a small one by the large row. Threads never write the same
row: the small rows go by columns of fine cells, first the even columns, then the odd ones,
and the large rows likewise by slabs of coarse cells; the sums, and so the results, do not
depend on the number of threads.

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
    viscosity,
    weight,
    weight_slope,
)


@njit(inline="always", cache=True)
def _receives(i, kind, pending):
    """Wall and pending inflow rows are moved by rules, not forces: they receive nothing."""
    return kind[i] != WALL and not pending[i]


@njit(inline="always", cache=True)
def _pairs_of(i, forward, pos, vel, temp, radius, kind, pending, origin, gh, gd, gs, r_other_max,
              c_int, c_con, wkind, acc, u_sum, density, stiffness, tdot, wall_weight):
    """The pairs of row `i` with the rows of one grid (cells `gs`, size `gh`, dims `gd`), each
    pair's terms added to both rows that receive them. With `forward` only partners `j > i`
    (so that a pair within one grid is taken once, by its lower row); without it, every
    partner (the pairs of a large row with the small ones). Returns the force of the wall
    partners on `i` (x, y, z; repulsion, for the log's wall impulse)."""
    xi = pos[i, 0]
    yi = pos[i, 1]
    zi = pos[i, 2]
    ri = radius[i]
    Ti = temp[i]
    uix = vel[i, 0]
    uiy = vel[i, 1]
    uiz = vel[i, 2]
    recv_i = _receives(i, kind, pending)
    wall_i = kind[i] == WALL
    fx = 0.0  # the sums of row i, added to its rows at the end
    fy = 0.0
    fz = 0.0
    sx = 0.0
    sy = 0.0
    sz = 0.0
    wsum = 0.0
    K = 0.0
    dT = 0.0
    ww = 0.0
    wfx = 0.0
    wfy = 0.0
    wfz = 0.0
    reach = int(math.ceil((ri + r_other_max) / gh))
    cx = cell_coord(xi, origin[0], gh, gd[0])
    cy = cell_coord(yi, origin[1], gh, gd[1])
    cz = cell_coord(zi, origin[2], gh, gd[2])
    # rows are in cell order, x-major: columns before i's (and lines before its own in its
    # column) hold only rows j < i
    for ax in range(max(cx - reach, 0) if not forward else cx, min(cx + reach, gd[0] - 1) + 1):
        ay0 = cy if forward and ax == cx else max(cy - reach, 0)
        for ay in range(ay0, min(cy + reach, gd[1] - 1) + 1):
            row = (ax * gd[1] + ay) * gd[2]
            c0 = row + max(cz - reach, 0)
            c1 = row + min(cz + reach, gd[2] - 1)
            j0 = gs[c0]
            if forward and ax == cx and ay == cy:
                j0 = max(j0, i + 1)
            # cells along z are adjacent in memory: one contiguous row range
            for j in range(j0, gs[c1 + 1]):  # never i: it is in its own cell, before j0
                dx = xi - pos[j, 0]
                dy = yi - pos[j, 1]
                dz = zi - pos[j, 2]
                R = ri + radius[j]
                d2 = dx * dx + dy * dy + dz * dz
                if d2 >= R * R:
                    continue
                recv_j = _receives(j, kind, pending)
                if not (recv_i or recv_j):
                    continue
                d = math.sqrt(d2)
                w = weight(d, R, wkind)
                f = repulsion(c_int, w, d) / d if d > 0.0 else 0.0
                k = c_int * weight_slope(d, R, wkind)
                if recv_i:
                    fx += f * dx
                    fy += f * dy
                    fz += f * dz
                    sx += w * vel[j, 0]
                    sy += w * vel[j, 1]
                    sz += w * vel[j, 2]
                    wsum += w
                    K += k
                    if kind[j] != WALL:
                        dT += conduction(c_con, w, temp[j] - Ti)
                    else:
                        ww += w
                        wfx += f * dx
                        wfy += f * dy
                        wfz += f * dz
                if recv_j:
                    acc[j, 0] -= f * dx
                    acc[j, 1] -= f * dy
                    acc[j, 2] -= f * dz
                    u_sum[j, 0] += w * uix
                    u_sum[j, 1] += w * uiy
                    u_sum[j, 2] += w * uiz
                    density[j] += w
                    stiffness[j] += k
                    if not wall_i:
                        tdot[j] += conduction(c_con, w, Ti - temp[j])
                    else:
                        wall_weight[j] += w
                        wfx -= f * dx
                        wfy -= f * dy
                        wfz -= f * dz
    if recv_i:
        acc[i, 0] += fx
        acc[i, 1] += fy
        acc[i, 2] += fz
        u_sum[i, 0] += sx
        u_sum[i, 1] += sy
        u_sum[i, 2] += sz
        density[i] += wsum
        stiffness[i] += K
        tdot[i] += dT
        wall_weight[i] += ww
    return wfx, wfy, wfz


@njit(parallel=True, cache=True)
def _small_pairs(parity, pos, vel, temp, radius, kind, pending, origin, h, dims, start,
                 r_small_max, c_int, c_con, wkind, acc, u_sum, density, stiffness, tdot,
                 wall_weight):
    """The pairs among the small rows, by columns of fine cells (one x index) of one parity.
    A row of column `a` touches only rows of columns `a` and `a + 1` (the fine cell is as wide
    as the longest small pair), so the columns of one parity never write the same row."""
    per_column = dims[1] * dims[2]
    columns = (dims[0] - parity + 1) // 2
    wall = np.zeros((columns, 3))
    for c in prange(columns):
        a = 2 * c + parity
        for i in range(start[a * per_column], start[(a + 1) * per_column]):
            wx, wy, wz = _pairs_of(i, True, pos, vel, temp, radius, kind, pending, origin, h,
                                   dims, start, r_small_max, c_int, c_con, wkind, acc, u_sum,
                                   density, stiffness, tdot, wall_weight)
            wall[c, 0] += wx
            wall[c, 1] += wy
            wall[c, 2] += wz
    return wall[:, 0].sum(), wall[:, 1].sum(), wall[:, 2].sum()


@njit(parallel=True, cache=True)
def _large_pairs(parity, pos, vel, temp, radius, kind, pending, origin, h, dims, start, H, cdims,
                 cstart, r_small_max, r_large_max, c_int, c_con, wkind, acc, u_sum, density,
                 stiffness, tdot, wall_weight):
    """The pairs of the large rows (with the small ones, and among themselves), by slabs of two
    columns of coarse cells of one parity. Every row a large row of coarse column `a` touches
    lies within one coarse cell of it (columns `a - 1` to `a + 1`), so slabs four columns
    apart never write the same row."""
    per_column = cdims[1] * cdims[2]
    slabs = (cdims[0] + 1) // 2
    own = (slabs - parity + 1) // 2
    wall = np.zeros((own, 3))
    for c in prange(own):
        slab = 2 * c + parity
        a1 = min(2 * slab + 2, cdims[0])
        for i in range(cstart[2 * slab * per_column], cstart[a1 * per_column]):
            wx, wy, wz = _pairs_of(i, False, pos, vel, temp, radius, kind, pending, origin, h,
                                   dims, start, r_small_max, c_int, c_con, wkind, acc, u_sum,
                                   density, stiffness, tdot, wall_weight)
            wx2, wy2, wz2 = _pairs_of(i, True, pos, vel, temp, radius, kind, pending, origin, H,
                                      cdims, cstart, r_large_max, c_int, c_con, wkind, acc,
                                      u_sum, density, stiffness, tdot, wall_weight)
            wall[c, 0] += wx + wx2
            wall[c, 1] += wy + wy2
            wall[c, 2] += wz + wz2
    return wall[:, 0].sum(), wall[:, 1].sum(), wall[:, 2].sum()


@njit(parallel=True, cache=True)
def _zero(n, acc, u_sum, density, stiffness, tdot, wall_weight):
    for i in prange(n):
        for a in range(3):
            acc[i, a] = 0.0
            u_sum[i, a] = 0.0
        density[i] = 0.0
        stiffness[i] = 0.0
        tdot[i] = 0.0
        wall_weight[i] = 0.0


@njit(parallel=True, cache=True)
def _finish(pos, vel, mass, radius, kind, pending, n, box, open_face, c_dis, c_int, c_vis, wkind,
            acc, u_avg, density, stiffness, tdot, wall_weight):
    """Per row, after the pair sums: the open faces' virtual neighbours (§4.5), the normalised
    viscosity (eq. 6), force to acceleration, and the neighbour-averaged velocity. `acc` holds
    the repulsion sum, `u_avg` the sum `S = sum_j w_ij u_j` over the real neighbours; the
    viscous sum is `sum_j w_ij (u_j - u_i) = S - u_i sum_j w_ij`. Returns the viscous force of
    the wall neighbours (at rest) on the gas, `-c_vis u_i sum_wall w_ij / sum_j w_ij`."""
    wall = np.zeros((PAIR_BLOCKS, 3))
    for b in prange(PAIR_BLOCKS):
        for i in range(b * n // PAIR_BLOCKS, (b + 1) * n // PAIR_BLOCKS):
            if not _receives(i, kind, pending):  # its sums stayed at the zeros of `_zero`
                for a in range(3):
                    u_avg[i, a] = vel[i, a]
                continue
            vfx, vfy, vfz, vw, vK = open_face_support(pos, i, radius[i], box, open_face, c_dis,
                                                      c_int, wkind)
            w_real = density[i]
            wsum = w_real + vw
            inv_m = 1.0 / mass[i]
            norm = 1.0 / (1.0 + wsum)
            wall_share = wall_weight[i] / wsum if wsum > 0.0 else 0.0
            for a in range(3):
                u = vel[i, a]
                s = u_avg[i, a]
                vf = vfx if a == 0 else (vfy if a == 1 else vfz)
                acc[i, a] = (acc[i, a] + vf + viscosity(c_vis, s, u, w_real, wsum)) * inv_m
                u_avg[i, a] = (u + s + vw * u) * norm
                wall[b, a] -= c_vis * wall_share * u
            density[i] = wsum
            stiffness[i] += vK
    return wall[:, 0].sum(), wall[:, 1].sum(), wall[:, 2].sum()


# The final pass splits the rows into this many blocks, each summing its own wall force, so
# that the total needs no shared accumulator (numba cannot reduce the kernel's loop).
PAIR_BLOCKS = 256


def _pair_pass(pos, vel, temp, mass, radius, kind, pending, n, grid, box, open_face, c_dis,
               c_int, c_vis, c_con, wkind, out):
    """Fills the per-particle outputs; returns the walls' total force on the gas (x, y, z)."""
    fields = (out.acc, out.u_avg, out.density, out.stiffness, out.tdot, out.wall_weight)
    _zero(n, *fields)
    total = np.zeros(3)
    for parity in (0, 1):
        total += _small_pairs(parity, pos, vel, temp, radius, kind, pending, grid.origin,
                              grid.h, grid.dims, grid.start, grid.r_small_max, c_int, c_con,
                              wkind, *fields)
    if grid.has_large:
        for parity in (0, 1):
            total += _large_pairs(parity, pos, vel, temp, radius, kind, pending, grid.origin,
                                  grid.h, grid.dims, grid.start, grid.H, grid.cdims,
                                  grid.cstart, grid.r_small_max, grid.r_large_max, c_int,
                                  c_con, wkind, *fields)
    total += _finish(pos, vel, mass, radius, kind, pending, n, box, open_face, c_dis, c_int,
                     c_vis, wkind, *fields)
    return tuple(float(v) for v in total)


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
        self.wall_weight = np.zeros(capacity)  # sum of w_ij over wall neighbours (scratch)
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
        p.position, p.velocity, p.temperature, p.mass, p.radius, p.kind, p.pending, p.n, grid,
        np.asarray(box, np.float64), np.asarray(open_face, np.bool_), float(c_dis),
        float(c_int), float(c_vis), float(c_con), int(wkind), out)
    return out
