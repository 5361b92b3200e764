"""Neighbour search: cell lists for mixed radii, built by a stable counting sort.

Particles interact when `d < r_i + r_j`. Hot flames are up to ~1.84 times the radius of air, and
one grid sized for them would put ~6 times as many candidates in every cell. So there are two
grids: particles with `r <= r_cut` ("small": air, walls, warm air) in a fine grid of cell size
`2 r_small_max`, and the few larger ones in a coarse grid of cell size `2 r_large_max`.
`bin_particles` sorts the particle arrays physically (small ones first, in fine-cell order, then
large ones in coarse-cell order) so each cell is a contiguous row range and memory access in the
pair pass follows space.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from .particles import Particles


@dataclass
class CellGrid:
    """Both grids of one binning. `start[c]:start[c+1]` are the rows of fine cell `c`;
    `cstart` likewise for the coarse grid (rows offset by `n_small`)."""

    origin: np.ndarray  # (3,) float64, lower corner of both grids
    h: float  # fine cell size
    dims: np.ndarray  # (3,) int64
    start: np.ndarray  # (n_fine_cells + 1,) int64
    H: float  # coarse cell size
    cdims: np.ndarray
    cstart: np.ndarray
    r_small_max: float
    r_large_max: float
    n_small: int

    @property
    def has_large(self) -> bool:
        return bool(self.cstart[-1] > self.cstart[0])


@njit(inline="always", cache=True)
def cell_coord(x, origin, h, dim):
    """Cell index of coordinate `x` on one axis, clamped into the grid."""
    c = int(math.floor((x - origin) / h))
    return min(max(c, 0), dim - 1)


@njit(parallel=True, cache=True)
def _cell_keys(pos, radius, n, r_cut, origin, h, dims, H, cdims, keys):
    n_fine = dims[0] * dims[1] * dims[2]
    for i in prange(n):
        if radius[i] > r_cut:
            cx = cell_coord(pos[i, 0], origin[0], H, cdims[0])
            cy = cell_coord(pos[i, 1], origin[1], H, cdims[1])
            cz = cell_coord(pos[i, 2], origin[2], H, cdims[2])
            keys[i] = n_fine + (cx * cdims[1] + cy) * cdims[2] + cz
        else:
            cx = cell_coord(pos[i, 0], origin[0], h, dims[0])
            cy = cell_coord(pos[i, 1], origin[1], h, dims[1])
            cz = cell_coord(pos[i, 2], origin[2], h, dims[2])
            keys[i] = (cx * dims[1] + cy) * dims[2] + cz


@njit(cache=True)
def counting_sort(keys, n_keys):
    """Stable counting sort: returns (order, start) with `keys[order]` ascending and
    `start[k]:start[k+1]` the positions holding key `k`."""
    n = len(keys)
    start = np.zeros(n_keys + 1, np.int64)
    for i in range(n):
        start[keys[i] + 1] += 1
    for k in range(n_keys):
        start[k + 1] += start[k]
    fill = start[:-1].copy()
    order = np.empty(n, np.int64)
    for i in range(n):
        k = keys[i]
        order[fill[k]] = i
        fill[k] += 1
    return order, start


@njit(parallel=True, cache=True)
def radius_maxima(radius, n, r_cut):
    """(largest radius <= r_cut, largest radius > r_cut) over rows [0, n); -inf where none.
    One parallel pass instead of numpy's masks, gathers and maxima."""
    blocks = 64
    small = np.full(blocks, -np.inf)
    large = np.full(blocks, -np.inf)
    for b in prange(blocks):
        s = -np.inf
        g = -np.inf
        for i in range(b * n // blocks, (b + 1) * n // blocks):
            r = radius[i]
            if r <= r_cut:
                s = max(s, r)
            else:
                g = max(g, r)
        small[b] = s
        large[b] = g
    return small.max(), large.max()


def _dims(box, pad, h):
    return np.array([max(1, int(math.ceil((L + 2 * pad) / h))) for L in box], np.int64)


def bin_particles(p: Particles, box, r_cut: float) -> CellGrid:
    """Sort `p` into cell order (in place) and return the cell lists of both grids."""
    n = p.n
    radius = p.radius
    r_small_max, r_large_max = radius_maxima(radius, n, float(r_cut))
    r_small_max = float(r_small_max) if r_small_max > -np.inf else r_cut
    r_large_max = float(r_large_max) if r_large_max > -np.inf else r_small_max
    pad = max(2.0 * r_large_max, 0.5)
    origin = np.full(3, -pad)
    h = 2.0 * r_small_max
    H = 2.0 * r_large_max
    dims = _dims(box, pad, h)
    cdims = _dims(box, pad, H) if r_large_max > r_small_max else np.ones(3, np.int64)
    n_fine = int(np.prod(dims))
    n_keys = n_fine + int(np.prod(cdims))
    keys = np.empty(n, np.int64)
    _cell_keys(p.position, radius, n, r_cut, origin, h, dims, H, cdims, keys)
    order, start = counting_sort(keys, n_keys)
    p.permute(order)
    return CellGrid(origin=origin, h=h, dims=dims, start=start[: n_fine + 1], H=H, cdims=cdims,
                    cstart=start[n_fine:], r_small_max=r_small_max, r_large_max=r_large_max,
                    n_small=int(start[n_fine]))
