"""Splatting particles into a voxel grid, and shading the voxels.

The grid covers the domain box plus a margin of ``MARGIN`` voxels on every
side, so the 3x3x3 kernel of a particle inside the box never leaves the grid.
Voxel (i, j, k) has its centre at ``origin + (i + 0.5, j + 0.5, k + 0.5) * voxel``.

Each particle is spread with the triangular-shaped-cloud kernel (quadratic
B-spline, 3 voxels wide per axis).  Its weights sum to exactly one, so the
total splatted quantity is conserved; it is smooth enough that particles
about one voxel in size blend into a continuous medium.

Grid channels (float32, array (nx, ny, nz, 4)):
  after :func:`splat`  0: absorbing volume fraction, 1: emitting volume
                       fraction, 2: emitting fraction x temperature, 3: 0
  after :func:`shade`  0: absorbing volume fraction (sigma / extinction),
                       1-3: emitted linear RGB radiance density
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

MARGIN = 2
MAX_VOXELS = 120_000_000  # about 1.9 GB of float32 x 4 channels


@dataclass(frozen=True)
class Grid:
    origin: np.ndarray  # (3,) float64, world position of the grid's low corner
    voxel: float
    shape: tuple[int, int, int]

    @property
    def upper(self) -> np.ndarray:
        return self.origin + np.asarray(self.shape, dtype=np.float64) * self.voxel


def make_grid(domain_size, voxel: float) -> Grid:
    """Grid over [0,Lx]x[0,Ly]x[0,Lz] (``domain_size`` (3,)) plus the margin."""
    L = np.asarray(domain_size, dtype=np.float64).reshape(3)
    if np.any(~np.isfinite(L)) or np.any(L <= 0):
        raise ValueError(f"domain_size must be three positive lengths, got {L.tolist()}")
    n = np.ceil(L / voxel - 1e-9).astype(np.int64) + 2 * MARGIN
    if int(np.prod(n)) > MAX_VOXELS:
        raise ValueError(
            f"voxel_size {voxel} gives a {n[0]}x{n[1]}x{n[2]} grid for domain {L.tolist()}; "
            "use a larger voxel_size"
        )
    return Grid(np.full(3, -MARGIN * voxel), float(voxel), (int(n[0]), int(n[1]), int(n[2])))


def particle_weights(frame: dict, settings, voxel: float):
    """Pick the particles to splat and their weights.

    Returns ``(position (M,3) f32, w_abs (M,) f32, w_emit (M,) f32, temperature (M,) f32)``.
    Weights are particle volume / voxel volume, so the splatted channels are
    volume fractions.  Flames absorb and emit; hot air (optional) emits with
    ``hot_air_weight`` and absorbs with ``hot_air_absorption``.
    """
    kind = np.asarray(frame["kind"])
    temp = np.asarray(frame["temperature"], dtype=np.float32)
    sel = kind == 1
    if settings.hot_air:
        hot = (kind == 0) & (temp > settings.ambient_temperature + settings.hot_air_threshold)
        sel = sel | hot
    idx = np.flatnonzero(sel)
    pos = np.ascontiguousarray(np.asarray(frame["position"])[idx], dtype=np.float32)
    radius = np.asarray(frame["radius"], dtype=np.float64)[idx]
    vol = (4.0 / 3.0 * math.pi / voxel**3) * radius**3
    is_flame = kind[idx] == 1
    w_abs = np.where(is_flame, vol, vol * settings.hot_air_absorption).astype(np.float32)
    w_emit = np.where(is_flame, vol, vol * settings.hot_air_weight).astype(np.float32)
    return pos, w_abs, w_emit, np.ascontiguousarray(temp[idx])


@njit(parallel=True, cache=True)
def _splat_kernel(pos, w_abs, w_emit, temp, origin, inv_vox, nx, ny, nz):
    n = pos.shape[0]
    base = np.empty((n, 3), np.int64)
    frac = np.empty((n, 3), np.float64)
    shape = (nx, ny, nz)
    for p in prange(n):
        for a in range(3):
            u = (pos[p, a] - origin[a]) * inv_vox - 0.5  # in units of voxel centres
            if not (u == u):  # NaN position: park it; it is still counted
                u = 0.0
            i = int(math.floor(u + 0.5))
            d = u - i
            # Clamp stray particles to the grid; the weights still sum to 1.
            if i < 1:
                i, d = 1, 0.0
            elif i > shape[a] - 2:
                i, d = shape[a] - 2, 0.0
            base[p, a] = i
            frac[p, a] = d

    # Bucket particles by slabs of 3 voxels along x (counting sort, stable).
    # A particle in slab s touches x voxels 3s-1 .. 3s+3, so slabs of the same
    # parity never share a voxel and can be filled in parallel without races;
    # the fixed order also makes the result independent of the thread count.
    nslab = (nx + 2) // 3
    count = np.zeros(nslab + 1, np.int64)
    for p in range(n):
        count[base[p, 0] // 3 + 1] += 1
    for s in range(nslab):
        count[s + 1] += count[s]
    order = np.empty(n, np.int64)
    fill = count[:nslab].copy()
    for p in range(n):
        s = base[p, 0] // 3
        order[fill[s]] = p
        fill[s] += 1

    grid = np.zeros((nx, ny, nz, 4), np.float32)
    for parity in range(2):
        for h in prange((nslab - parity + 1) // 2):
            s = 2 * h + parity
            for q in range(count[s], count[s + 1]):
                p = order[q]
                i0, j0, k0 = base[p, 0], base[p, 1], base[p, 2]
                dx, dy, dz = frac[p, 0], frac[p, 1], frac[p, 2]
                wx = (0.5 * (0.5 - dx) ** 2, 0.75 - dx * dx, 0.5 * (0.5 + dx) ** 2)
                wy = (0.5 * (0.5 - dy) ** 2, 0.75 - dy * dy, 0.5 * (0.5 + dy) ** 2)
                wz = (0.5 * (0.5 - dz) ** 2, 0.75 - dz * dz, 0.5 * (0.5 + dz) ** 2)
                wa = w_abs[p]
                we = w_emit[p]
                wt = w_emit[p] * temp[p]
                for a in range(3):
                    for b in range(3):
                        wab = wx[a] * wy[b]
                        for c in range(3):
                            w = wab * wz[c]
                            i, j, k = i0 - 1 + a, j0 - 1 + b, k0 - 1 + c
                            grid[i, j, k, 0] += wa * w
                            grid[i, j, k, 1] += we * w
                            grid[i, j, k, 2] += wt * w
    return grid


def splat(pos, w_abs, w_emit, temp, grid: Grid) -> np.ndarray:
    """Splat M particles into a fresh (nx, ny, nz, 4) float32 array.

    ``pos`` (M,3), ``w_abs`` / ``w_emit`` / ``temp`` (M,).  Channel sums equal
    ``sum(w_abs)``, ``sum(w_emit)`` and ``sum(w_emit * temp)`` (up to float32
    rounding).
    """
    nx, ny, nz = grid.shape
    return _splat_kernel(
        np.ascontiguousarray(pos, dtype=np.float32),
        np.ascontiguousarray(w_abs, dtype=np.float32),
        np.ascontiguousarray(w_emit, dtype=np.float32),
        np.ascontiguousarray(temp, dtype=np.float32),
        np.ascontiguousarray(grid.origin, dtype=np.float64),
        1.0 / grid.voxel,
        nx,
        ny,
        nz,
    )


@njit(parallel=True, cache=True)
def _shade_kernel(g, lut, t_min, t_scale, emission):
    nx, ny, nz = g.shape[0], g.shape[1], g.shape[2]
    nl = lut.shape[0]
    lo = np.full((nx, 3), 1 << 30, np.int64)
    hi = np.full((nx, 3), -1, np.int64)
    for i in prange(nx):
        for j in range(ny):
            for k in range(nz):
                cell = g[i, j, k]
                a = cell[0]
                e = cell[1]
                if e > 0.0:
                    t = (cell[2] / e - t_min) * t_scale
                    if t < 0.0:
                        t = 0.0
                    elif t > nl - 1:
                        t = nl - 1.0
                    m = int(t)
                    if m > nl - 2:
                        m = nl - 2
                    f = t - m
                    s = e * emission
                    cell[1] = s * ((1.0 - f) * lut[m, 0] + f * lut[m + 1, 0])
                    cell[2] = s * ((1.0 - f) * lut[m, 1] + f * lut[m + 1, 1])
                    cell[3] = s * ((1.0 - f) * lut[m, 2] + f * lut[m + 1, 2])
                else:
                    cell[1] = 0.0
                    cell[2] = 0.0
                    cell[3] = 0.0
                if a > 0.0 or e > 0.0:
                    if j < lo[i, 1]:
                        lo[i, 1] = j
                    if j > hi[i, 1]:
                        hi[i, 1] = j
                    if k < lo[i, 2]:
                        lo[i, 2] = k
                    if k > hi[i, 2]:
                        hi[i, 2] = k
                    lo[i, 0] = i
                    hi[i, 0] = i
    return lo, hi


def shade(g: np.ndarray, lut: np.ndarray, t_min: float, t_max: float, emission: float):
    """Turn splatted channels into (absorber, emitted RGB) in place.

    ``g`` (nx, ny, nz, 4) float32 from :func:`splat`; ``lut`` (L, 3) over
    [t_min, t_max].  Returns the occupied voxel range ``(lo (3,), hi (3,))``
    inclusive, or ``None`` if the grid is empty.
    """
    t_scale = (lut.shape[0] - 1) / max(t_max - t_min, 1e-9)
    lo, hi = _shade_kernel(g, np.ascontiguousarray(lut, np.float32), float(t_min), float(t_scale), float(emission))
    lo = lo.min(axis=0)
    hi = hi.max(axis=0)
    if np.any(hi < lo):
        return None
    return lo, hi
