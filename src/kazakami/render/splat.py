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


def make_grid(domain_size, voxel: float, margin: int = MARGIN) -> Grid:
    """Grid over [0,Lx]x[0,Ly]x[0,Lz] (``domain_size`` (3,)) plus ``margin``
    voxels on each side."""
    L = np.asarray(domain_size, dtype=np.float64).reshape(3)
    if np.any(~np.isfinite(L)) or np.any(L <= 0):
        raise ValueError(f"domain_size must be three positive lengths, got {L.tolist()}")
    n = np.ceil(L / voxel - 1e-9).astype(np.int64) + 2 * margin
    if int(np.prod(n)) > MAX_VOXELS:
        raise ValueError(
            f"voxel_size {voxel} gives a {n[0]}x{n[1]}x{n[2]} grid for domain {L.tolist()}; "
            "use a larger voxel_size"
        )
    return Grid(np.full(3, -margin * voxel), float(voxel), (int(n[0]), int(n[1]), int(n[2])))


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
            if u != u:  # NaN position: park it; it is still counted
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
def _blur_kernel(g, lo, hi, passes):
    # Binomial [1, 2, 1] / 4 along each axis in turn, channels 0-2, inside
    # the block lo..hi (exclusive); the block ends reflect, which conserves
    # the sums.  prange runs over the lines across the blurred axis.
    x0, y0, z0 = lo[0], lo[1], lo[2]
    x1, y1, z1 = hi[0], hi[1], hi[2]
    for _ in range(passes):
        for i in prange(x0, x1):  # along z
            for j in range(y0, y1):
                for c in range(3):
                    prev = g[i, j, z0, c]
                    for k in range(z0, z1):
                        cur = g[i, j, k, c]
                        nxt = g[i, j, k + 1, c] if k + 1 < z1 else cur
                        g[i, j, k, c] = 0.5 * cur + 0.25 * (prev + nxt)
                        prev = cur
        for i in prange(x0, x1):  # along y
            for k in range(z0, z1):
                for c in range(3):
                    prev = g[i, y0, k, c]
                    for j in range(y0, y1):
                        cur = g[i, j, k, c]
                        nxt = g[i, j + 1, k, c] if j + 1 < y1 else cur
                        g[i, j, k, c] = 0.5 * cur + 0.25 * (prev + nxt)
                        prev = cur
        for j in prange(y0, y1):  # along x
            for k in range(z0, z1):
                for c in range(3):
                    prev = g[x0, j, k, c]
                    for i in range(x0, x1):
                        cur = g[i, j, k, c]
                        nxt = g[i + 1, j, k, c] if i + 1 < x1 else cur
                        g[i, j, k, c] = 0.5 * cur + 0.25 * (prev + nxt)
                        prev = cur


def smooth(g: np.ndarray, grid: Grid, pos: np.ndarray, passes: int) -> None:
    """Blur the splatted channels 0-2 of ``g`` (nx, ny, nz, 4) in place with
    ``passes`` binomial [1, 2, 1] / 4 passes per axis.

    Each pass adds half a voxel squared to the kernel variance (TSC alone has
    a quarter), which turns sparse particles into a continuous medium
    instead of grains.  The ends of the blurred block reflect, so channel
    sums are conserved.  Only the block around the particles ``pos`` (M, 3)
    is touched.
    """
    if passes <= 0 or len(pos) == 0:
        return
    lo, hi = particle_block(grid, pos, passes)
    _blur_kernel(g, lo, hi, int(passes))


def particle_block(grid: Grid, pos: np.ndarray, passes: int) -> tuple[np.ndarray, np.ndarray]:
    """Voxel index range [lo, hi) (two (3,) int64) that splatting ``pos``
    (M, 3) and ``passes`` blur passes can have touched."""
    n = np.asarray(grid.shape, dtype=np.int64)
    if len(pos) == 0:
        return np.zeros(3, np.int64), np.zeros(3, np.int64)
    with np.errstate(invalid="ignore"):
        cell = np.floor((np.nan_to_num(pos) - grid.origin) / grid.voxel).astype(np.int64)
    lo = np.clip(cell.min(axis=0) - 2 - passes, 0, n - 1)
    hi = np.clip(cell.max(axis=0) + 3 + passes, 1, n)
    return lo.astype(np.int64), hi.astype(np.int64)


@njit(parallel=True, cache=True)
def _shade_kernel(g, lut, t_min, t_scale, emission, block, origin, voxel, r_lo, r_hi):
    nx, ny, nz = g.shape[0], g.shape[1], g.shape[2]
    nl = lut.shape[0]
    lo = np.full((nx, 3), 1 << 30, np.int64)
    hi = np.full((nx, 3), -1, np.int64)
    power = np.zeros((nx, 3))  # emitted radiance summed per x slice
    moment = np.zeros((nx, 3))  # luminance-weighted position sums
    occ = np.zeros(
        ((nx + block - 1) // block, (ny + block - 1) // block, (nz + block - 1) // block), np.uint8
    )
    for i in prange(r_lo[0], r_hi[0]):
        for j in range(r_lo[1], r_hi[1]):
            for k in range(r_lo[2], r_hi[2]):
                a = g[i, j, k, 0]
                e = g[i, j, k, 1]
                if e > 0.0:
                    t = (g[i, j, k, 2] / e - t_min) * t_scale
                    if t < 0.0:
                        t = 0.0
                    elif t > nl - 1:
                        t = nl - 1.0
                    m = int(t)
                    if m > nl - 2:
                        m = nl - 2
                    f = t - m
                    s = e * emission
                    r = s * ((1.0 - f) * lut[m, 0] + f * lut[m + 1, 0])
                    gg = s * ((1.0 - f) * lut[m, 1] + f * lut[m + 1, 1])
                    b = s * ((1.0 - f) * lut[m, 2] + f * lut[m + 1, 2])
                    g[i, j, k, 1] = r
                    g[i, j, k, 2] = gg
                    g[i, j, k, 3] = b
                    power[i, 0] += r
                    power[i, 1] += gg
                    power[i, 2] += b
                    lum = r + gg + b
                    moment[i, 0] += lum * (origin[0] + (i + 0.5) * voxel)
                    moment[i, 1] += lum * (origin[1] + (j + 0.5) * voxel)
                    moment[i, 2] += lum * (origin[2] + (k + 0.5) * voxel)
                else:
                    g[i, j, k, 1] = 0.0
                    g[i, j, k, 2] = 0.0
                    g[i, j, k, 3] = 0.0
                if a > 0.0 or e > 0.0:
                    lo[i, 0] = i
                    hi[i, 0] = i
                    lo[i, 1] = min(lo[i, 1], j)
                    hi[i, 1] = max(hi[i, 1], j)
                    lo[i, 2] = min(lo[i, 2], k)
                    hi[i, 2] = max(hi[i, 2], k)
                    # A trilinear sample in voxels (i..i+1, j..j+1, k..k+1)
                    # is looked up in the block of (i, j, k), so this voxel
                    # marks its own block and, on a block's low face, the
                    # block before.  (Concurrent writes all store 1.)
                    bi, bj, bk = i // block, j // block, k // block
                    ci = bi - 1 if (i % block == 0 and bi > 0) else bi
                    cj = bj - 1 if (j % block == 0 and bj > 0) else bj
                    ck = bk - 1 if (k % block == 0 and bk > 0) else bk
                    occ[bi, bj, bk] = 1
                    occ[ci, bj, bk] = 1
                    occ[bi, cj, bk] = 1
                    occ[bi, bj, ck] = 1
                    occ[ci, cj, bk] = 1
                    occ[ci, bj, ck] = 1
                    occ[bi, cj, ck] = 1
                    occ[ci, cj, ck] = 1
    return lo, hi, power, moment, occ


@dataclass
class Shaded:
    """What :func:`shade` learns about the grid besides shading it."""

    lo: np.ndarray  # (3,) int, lowest non-empty voxel index per axis
    hi: np.ndarray  # (3,) int, highest (inclusive)
    occupancy: np.ndarray  # (bx, by, bz) uint8 per block of BLOCK^3 voxels
    power: np.ndarray  # (3,) emitted linear RGB radiance x volume
    centroid: np.ndarray  # (3,) world position, luminance-weighted


def shade(
    g: np.ndarray, lut: np.ndarray, t_min: float, t_max: float, emission: float, grid: Grid,
    block: int = 4, region=None,
):
    """Turn splatted channels into (absorber, emitted RGB) in place.

    ``g`` (nx, ny, nz, 4) float32 from :func:`splat`; ``lut`` (L, 3) over
    [t_min, t_max].  ``region``: optional voxel range ``(lo, hi)`` (see
    :func:`particle_block`) outside which ``g`` is known to be empty.
    Returns a :class:`Shaded`, or ``None`` if the grid is empty.
    """
    if region is None:
        region = (np.zeros(3, np.int64), np.asarray(grid.shape, np.int64))
    t_scale = (lut.shape[0] - 1) / max(t_max - t_min, 1e-9)
    lo, hi, power, moment, occ = _shade_kernel(
        g, np.ascontiguousarray(lut, np.float32), float(t_min), float(t_scale), float(emission),
        int(block), np.asarray(grid.origin, np.float64), float(grid.voxel),
        np.asarray(region[0], np.int64), np.asarray(region[1], np.int64),
    )
    lo = lo.min(axis=0)
    hi = hi.max(axis=0)
    if np.any(hi < lo):
        return None
    pw = power.sum(axis=0)
    total = pw.sum()
    cen = moment.sum(axis=0) / total if total > 0 else 0.5 * (grid.origin + grid.upper)
    return Shaded(lo, hi, occ, pw * grid.voxel**3, cen)
