"""Emission-absorption ray marching through the shaded voxel grid.

Per pixel, a ray from the eye is clipped to the occupied part of the grid
and to the ground plane, then marched front to back with a fixed step:

    sigma = extinction * a(x)          absorption coefficient (1/length)
    alpha = 1 - exp(-sigma * dt)       opacity of the step
    E    += T * e(x) * dt * alpha / (sigma dt)   emitted radiance (exact for
                                                  a constant segment)
    S    += T * alpha * smoke_color    ambient light scattered by the smoke
    T    *= 1 - alpha                  transmittance

where a(x) is the absorbing volume fraction and e(x) the emitted radiance
density, both trilinearly interpolated.  Marching stops once T < 1e-3.
Blocks of ``BLOCK``^3 voxels known to be empty are skipped whole; samples
stay on the same lattice along the ray, so skipping does not change the
image.  The result is composited later (see :mod:`kazakami.render.frame`)
as ``tone(E) + S + T * backdrop``, so a pixel whose ray meets no material
keeps the backdrop colour exactly.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

T_CUTOFF = 1e-3
BLOCK = 4


@njit(parallel=True, cache=True)
def _march_kernel(
    g, occ, origin, inv_vox, box_lo, box_hi, eye, fwd, right, up, tan_h, tan_v,
    width, height, row_order, dt, extinction, smoke, clip_ground,
):
    nx, ny, nz = g.shape[0], g.shape[1], g.shape[2]
    flat = g.reshape(-1)
    sz = 4
    sy = nz * 4
    sx = ny * nz * 4
    emit = np.zeros((height, width, 3), np.float32)
    scat = np.zeros((height, width, 3), np.float32)
    trans = np.ones((height, width), np.float32)
    for q in prange(height):
        row = row_order[q]
        y = (1.0 - 2.0 * (row + 0.5) / height) * tan_v
        for col in range(width):
            x = (2.0 * (col + 0.5) / width - 1.0) * tan_h
            d0 = fwd[0] + x * right[0] + y * up[0]
            d1 = fwd[1] + x * right[1] + y * up[1]
            d2 = fwd[2] + x * right[2] + y * up[2]
            inv_n = 1.0 / math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            d = (d0 * inv_n, d1 * inv_n, d2 * inv_n)
            # Slab test against the occupied box.
            t0 = 0.0
            t1 = 1e30
            for a in range(3):
                if abs(d[a]) < 1e-12:
                    if eye[a] < box_lo[a] or eye[a] > box_hi[a]:
                        t1 = -1.0
                else:
                    ta = (box_lo[a] - eye[a]) / d[a]
                    tb = (box_hi[a] - eye[a]) / d[a]
                    if ta > tb:
                        ta, tb = tb, ta
                    t0 = max(t0, ta)
                    t1 = min(t1, tb)
            if clip_ground and d[1] < 0.0 and eye[1] > 0.0:
                t1 = min(t1, -eye[1] / d[1])
            if t1 <= t0:
                continue
            tr = 1.0
            er = 0.0
            eg = 0.0
            eb = 0.0
            sr = 0.0
            sg = 0.0
            sb = 0.0
            # Voxel-space position and increment (voxel centres at integers).
            u0 = (eye[0] + t0 * d[0] - origin[0]) * inv_vox - 0.5
            u1 = (eye[1] + t0 * d[1] - origin[1]) * inv_vox - 0.5
            u2 = (eye[2] + t0 * d[2] - origin[2]) * inv_vox - 0.5
            du0 = d[0] * dt * inv_vox
            du1 = d[1] * dt * inv_vox
            du2 = d[2] * dt * inv_vox
            span = t1 - t0
            nstep = int(span / dt) + 1
            s = 0
            while s < nstep:
                seg = dt
                h = 0.5  # sample at the middle of each step
                if s == nstep - 1:
                    seg = span - (nstep - 1) * dt
                    if seg <= 0.0:
                        break
                    h = 0.5 * seg / dt
                v0 = u0 + (s + h) * du0
                v1 = u1 + (s + h) * du1
                v2 = u2 + (s + h) * du2
                i = int(math.floor(v0))
                j = int(math.floor(v1))
                k = int(math.floor(v2))
                if i < 0 or j < 0 or k < 0 or i > nx - 2 or j > ny - 2 or k > nz - 2:
                    s += 1
                    continue
                bi = i // BLOCK
                bj = j // BLOCK
                bk = k // BLOCK
                if occ[bi, bj, bk] == 0:
                    # Jump to the first lattice sample past this empty block.
                    texit = 1e30
                    for _a, v, dv, b in ((0, v0, du0, bi), (1, v1, du1, bj), (2, v2, du2, bk)):
                        if dv > 1e-12:
                            texit = min(texit, ((b + 1) * BLOCK - v) / dv)
                        elif dv < -1e-12:
                            texit = min(texit, (b * BLOCK - v) / dv)
                    jump = int(math.floor(texit))
                    s += jump + 1 if jump > 0 else 1
                    continue
                fx = v0 - i
                fy = v1 - j
                fz = v2 - k
                gx = 1.0 - fx
                gy = 1.0 - fy
                gz = 1.0 - fz
                w000 = gx * gy * gz
                w001 = gx * gy * fz
                w010 = gx * fy * gz
                w011 = gx * fy * fz
                w100 = fx * gy * gz
                w101 = fx * gy * fz
                w110 = fx * fy * gz
                w111 = fx * fy * fz
                o = i * sx + j * sy + k * sz
                acc0 = 0.0
                acc1 = 0.0
                acc2 = 0.0
                acc3 = 0.0
                for c in range(4):
                    v = (w000 * flat[o + c] + w001 * flat[o + sz + c]
                         + w010 * flat[o + sy + c] + w011 * flat[o + sy + sz + c]
                         + w100 * flat[o + sx + c] + w101 * flat[o + sx + sz + c]
                         + w110 * flat[o + sx + sy + c] + w111 * flat[o + sx + sy + sz + c])
                    if c == 0:
                        acc0 = v
                    elif c == 1:
                        acc1 = v
                    elif c == 2:
                        acc2 = v
                    else:
                        acc3 = v
                s += 1
                if acc0 <= 0.0 and acc1 <= 0.0 and acc2 <= 0.0 and acc3 <= 0.0:
                    continue
                tau = extinction * acc0 * seg
                if tau > 1e-6:
                    alpha = 1.0 - math.exp(-tau)
                    ew = tr * seg * alpha / tau
                else:
                    alpha = tau
                    ew = tr * seg
                er += ew * acc1
                eg += ew * acc2
                eb += ew * acc3
                sa = tr * alpha
                sr += sa * smoke[0]
                sg += sa * smoke[1]
                sb += sa * smoke[2]
                tr *= 1.0 - alpha
                if tr < T_CUTOFF:
                    break
            emit[row, col, 0] = er
            emit[row, col, 1] = eg
            emit[row, col, 2] = eb
            scat[row, col, 0] = sr
            scat[row, col, 1] = sg
            scat[row, col, 2] = sb
            trans[row, col] = tr
    return emit, scat, trans


def row_order(height: int, groups: int = 16) -> np.ndarray:
    """Interleaved row order (H,) int64, so that the contiguous chunks that
    numba hands to each thread cover the whole image and the expensive rows
    (through the fire) are shared evenly."""
    return np.concatenate([np.arange(s, height, groups) for s in range(groups)]).astype(np.int64)


def march(
    g, occ, grid, box_lo, box_hi, camera, step: float, extinction: float, smoke, clip_ground: bool
):
    """Ray-march the shaded grid ``g`` (nx, ny, nz, 4) float32.

    ``occ`` (ceil(nx/BLOCK), ceil(ny/BLOCK), ceil(nz/BLOCK)) uint8 is non-zero
    for blocks whose voxels a trilinear sample may need (see
    :func:`kazakami.render.splat.shade`).  ``box_lo`` / ``box_hi`` (3,)
    bound the region worth marching (world coordinates).  Returns
    ``(emitted (H,W,3) f32 linear, scattered (H,W,3) f32 display,
    transmittance (H,W) f32)``.
    """
    return _march_kernel(
        g,
        occ,
        np.ascontiguousarray(grid.origin, np.float64),
        1.0 / grid.voxel,
        np.asarray(box_lo, np.float64),
        np.asarray(box_hi, np.float64),
        np.asarray(camera.eye, np.float64),
        np.asarray(camera.forward, np.float64),
        np.asarray(camera.right, np.float64),
        np.asarray(camera.up, np.float64),
        float(camera.tan_h),
        float(camera.tan_v),
        int(camera.width),
        int(camera.height),
        row_order(camera.height),
        float(step * grid.voxel),
        float(extinction),
        np.asarray(smoke, np.float64),
        bool(clip_ground),
    )
