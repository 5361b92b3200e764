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

**Windows** (issue 27). The small rows of one fine cell (a block) share their candidates: the
rows of the lines of cells around it, each line one contiguous range of rows, are gathered
once into small local arrays (x, y, z, r and row, structure of arrays). Each row of the block
is then tested against the whole window by a branch-free loop that LLVM vectorises (four
candidates per AVX2 instruction), the mask turned into a compact list without a branch, and
the terms computed for the pairs on the list only. A large row is a block of its own. The
partners of a row are visited in row order as before, so the sums are the same bits as the
per-row scan's (`docs/performance.md`, issue 27).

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
def _window_lines(forward, i0, cx, cy, cz0, cz1, reach, gd, gs, ranges):
    """The row ranges of the candidates of a block of rows, `i0` onwards, of cells `cz0..cz1` of
    line `(cx, cy)` of one grid (size `gd`, cells `gs`), whose partners lie within `reach`
    cells: up to `(2 reach + 1)^2` lines, each one contiguous range of rows (cells along z are
    adjacent in memory), written into `ranges` in row order. With `forward` only the lines at
    or after the block's own, and its own from `i0` (the block's first row): a pair within one
    grid is taken once, by its lower row. Returns the number of ranges and their total rows."""
    nr = 0
    total = 0
    for ax in range(cx if forward else max(cx - reach, 0), min(cx + reach, gd[0] - 1) + 1):
        ay0 = cy if forward and ax == cx else max(cy - reach, 0)
        for ay in range(ay0, min(cy + reach, gd[1] - 1) + 1):
            row = (ax * gd[1] + ay) * gd[2]
            j0 = gs[row + max(cz0 - reach, 0)]
            if forward and ax == cx and ay == cy:
                j0 = i0
            j1 = gs[row + min(cz1 + reach, gd[2] - 1) + 1]
            if j1 > j0:
                ranges[nr, 0] = j0
                ranges[nr, 1] = j1
                nr += 1
                total += j1 - j0
    return nr, total


@njit(inline="always", cache=True)
def _gather(ranges, nr, pos, radius, wx, wy, wz, wr, wj):
    """The window: the positions, radii and rows of `ranges` copied into contiguous local
    arrays (structure of arrays), in row order, so that the distance test is a loop over
    unit-stride arrays."""
    k = np.uint64(0)
    for q in range(nr):
        j0 = np.uint64(ranges[q, 0])
        for j in range(j0, np.uint64(ranges[q, 1])):  # unsigned: no wrap-around (see _hits)
            wx[k] = pos[j, 0]
            wy[k] = pos[j, 1]
            wz[k] = pos[j, 2]
            wr[k] = radius[j]
            wj[k] = j
            k += np.uint64(1)
    return k


@njit(inline="always", cache=True)
def _hits(xi, yi, zi, ri, wx, wy, wz, wr, k0, k1, hit, idx):
    """The candidates `k0 <= k < k1` of the window that interact with (xi, yi, zi, ri)
    (`d < r_i + r_j`), as a compact list `idx[:m]` in window order; returns `m`. The test is
    branch-free and unit-stride, a loop LLVM vectorises; the list is built without a branch."""
    # unsigned indices: numba adds no wrap-around of negative ones, which would keep LLVM
    # from loading four candidates at once
    for k in range(np.uint64(k0), np.uint64(k1)):
        dx = xi - wx[k]
        dy = yi - wy[k]
        dz = zi - wz[k]
        R = ri + wr[k]
        # "not >=", as the per-row scan skipped: a NaN distance is a pair (and spreads the NaN
        # that the step's checks report), never silently dropped
        hit[k] = not (dx * dx + dy * dy + dz * dz >= R * R)
    m = np.uint64(0)
    for k in range(np.uint64(k0), np.uint64(k1)):
        idx[m] = k
        m += np.uint64(hit[k])
    return m


@njit(inline="always", cache=True)
def _add_pairs(i, wx, wy, wz, wr, wj, idx, m, pos, vel, temp, radius, kind, pending, c_int,
               c_con, wkind, acc, u_sum, density, stiffness, tdot, wall_weight):
    """The terms of the pairs of row `i` with the window's entries `idx[:m]` (its interacting
    partners, rows `wj[idx]`, in row order), each pair's terms added to both rows that receive
    them. Returns the force of the wall partners on `i` (x, y, z; repulsion, for the log's wall
    impulse)."""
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
    for q in range(m):
        k = idx[q]
        j = np.uint64(wj[k])  # unsigned: no wrap-around code on the many accesses to row j
        recv_j = _receives(j, kind, pending)
        if not (recv_i or recv_j):
            continue
        dx = xi - wx[k]
        dy = yi - wy[k]
        dz = zi - wz[k]
        R = ri + wr[k]
        d = math.sqrt(dx * dx + dy * dy + dz * dz)
        w = weight(d, R, wkind)
        f = repulsion(c_int, w, d) / d if d > 0.0 else 0.0
        kk = c_int * weight_slope(d, R, wkind)
        if recv_i:
            fx += f * dx
            fy += f * dy
            fz += f * dz
            sx += w * vel[j, 0]
            sy += w * vel[j, 1]
            sz += w * vel[j, 2]
            wsum += w
            K += kk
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
            stiffness[j] += kk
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


@njit(inline="always", cache=True)
def _block_pairs(forward, i0, i1, cx, cy, cz0, cz1, reach, gd, gs, pos, vel, temp, radius, kind,
                 pending, c_int, c_con, wkind, acc, u_sum, density, stiffness, tdot,
                 wall_weight, scratch, wall):
    """The pairs of the block of rows `i0..i1` (cells `cz0..cz1` of line `(cx, cy)` of one grid,
    or one row of another grid with `forward` false) with the rows of that grid: the window of
    their candidates gathered once, then for each row the branch-free test against it and the
    terms of the pairs found. Adds each row's wall partners' force to `wall` (x, y, z).
    Returns False (and does nothing) if the window does not fit the scratch arrays."""
    ranges, wx, wy, wz, wr, wj, hit, idx = scratch
    nr, total = _window_lines(forward, i0, cx, cy, cz0, cz1, reach, gd, gs, ranges)
    if total > len(wx):
        return False
    w = _gather(ranges, nr, pos, radius, wx, wy, wz, wr, wj)
    for i in range(i0, i1):
        # with `forward` the window starts with the block's own rows: partners j > i only
        k0 = i - i0 + 1 if forward else 0
        m = _hits(pos[i, 0], pos[i, 1], pos[i, 2], radius[i], wx, wy, wz, wr, k0, w, hit, idx)
        if m == 0:
            continue
        ax, ay, az = _add_pairs(i, wx, wy, wz, wr, wj, idx, m, pos, vel, temp, radius, kind,
                                pending, c_int, c_con, wkind, acc, u_sum, density, stiffness,
                                tdot, wall_weight)
        wall[0] += ax
        wall[1] += ay
        wall[2] += az
    return True


@njit(inline="always", cache=True)
def _scratch(capacity, lines):
    return (np.empty((lines, 2), np.int64), np.empty(capacity), np.empty(capacity),
            np.empty(capacity), np.empty(capacity), np.empty(capacity, np.int64),
            np.empty(capacity, np.bool_), np.empty(capacity, np.uint64))


# Fine cells per block of small rows: the block's window spans BLOCK_CELLS + 2 cells along z.
BLOCK_CELLS = 1


@njit(parallel=True, cache=True)
def _small_pairs(parity, pos, vel, temp, radius, kind, pending, origin, h, dims, start,
                 r_small_max, c_int, c_con, wkind, acc, u_sum, density, stiffness, tdot,
                 wall_weight):
    """The pairs among the small rows, by columns of fine cells (one x index) of one parity.
    A row of column `a` touches only rows of columns `a` and `a + 1` (the fine cell is as wide
    as the longest small pair), so the columns of one parity never write the same row. Within
    a column, blocks of BLOCK_CELLS cells along z share one window of candidates."""
    per_column = dims[1] * dims[2]
    columns = (dims[0] - parity + 1) // 2
    wall = np.zeros((columns, 3))
    for c in prange(columns):
        a = 2 * c + parity
        # every candidate lies in columns a and a + 1
        capacity = start[min(a + 2, dims[0]) * per_column] - start[a * per_column]
        scratch = _scratch(capacity, 9)
        for ay in range(dims[1]):
            row = (a * dims[1] + ay) * dims[2]
            for cz0 in range(0, dims[2], BLOCK_CELLS):
                cz1 = min(cz0 + BLOCK_CELLS, dims[2]) - 1
                i0 = start[row + cz0]
                i1 = start[row + cz1 + 1]
                if i1 == i0:
                    continue
                if not _block_pairs(True, i0, i1, a, ay, cz0, cz1, 1, dims, start, pos, vel,
                                    temp, radius, kind, pending, c_int, c_con, wkind, acc, u_sum,
                                    density, stiffness, tdot, wall_weight, scratch, wall[c]):
                    wall[c, :] = np.nan  # cannot happen: the scratch holds columns a, a + 1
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
        i_first = cstart[2 * slab * per_column]
        i_end = cstart[a1 * per_column]
        if i_end == i_first:
            continue
        # the candidates: the small rows of the fine columns within reach of the slab's large
        # rows (coarse columns 2 slab .. a1 - 1), and the large rows of coarse columns
        # 2 slab .. a1 (forward)
        reach_f = int(math.ceil((r_large_max + r_small_max) / h))
        f0 = max(cell_coord(origin[0] + 2 * slab * H, origin[0], h, dims[0]) - reach_f - 1, 0)
        f1 = min(cell_coord(origin[0] + a1 * H, origin[0], h, dims[0]) + reach_f + 2, dims[0])
        fine = start[f1 * dims[1] * dims[2]] - start[f0 * dims[1] * dims[2]]
        coarse = cstart[min(a1 + 1, cdims[0]) * per_column] - i_first
        lines = (2 * reach_f + 1) ** 2
        scratch = _scratch(max(fine, coarse), max(lines, 9))
        rowwall = np.zeros((2, 3))
        for i in range(i_first, i_end):
            ri = radius[i]
            rowwall[:, :] = 0.0
            reach = int(math.ceil((ri + r_small_max) / h))
            cz = cell_coord(pos[i, 2], origin[2], h, dims[2])
            ok = _block_pairs(False, i, i + 1, cell_coord(pos[i, 0], origin[0], h, dims[0]),
                              cell_coord(pos[i, 1], origin[1], h, dims[1]), cz, cz, reach, dims,
                              start, pos, vel, temp, radius, kind, pending, c_int, c_con, wkind,
                              acc, u_sum, density, stiffness, tdot, wall_weight, scratch,
                              rowwall[0])
            reach = int(math.ceil((ri + r_large_max) / H))
            cz = cell_coord(pos[i, 2], origin[2], H, cdims[2])
            ok &= _block_pairs(True, i, i + 1, cell_coord(pos[i, 0], origin[0], H, cdims[0]),
                               cell_coord(pos[i, 1], origin[1], H, cdims[1]), cz, cz, reach,
                               cdims, cstart, pos, vel, temp, radius, kind, pending, c_int,
                               c_con, wkind, acc, u_sum, density, stiffness, tdot, wall_weight,
                               scratch, rowwall[1])
            if not ok:
                wall[c, :] = np.nan  # cannot happen: the scratch holds every candidate
            for a in range(3):
                wall[c, a] += rowwall[0, a] + rowwall[1, a]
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
