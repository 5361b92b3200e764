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
The result is composited later (see :mod:`kazakami.render.frame`) as
``tone(E) + S + T * backdrop``, so a pixel whose ray meets no material keeps
the backdrop colour exactly.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

T_CUTOFF = 1e-3


@njit(parallel=True, cache=True)
def _march_kernel(
    g, origin, inv_vox, box_lo, box_hi, eye, fwd, right, up, tan_h, tan_v,
    width, height, row_order, dt, extinction, smoke, clip_ground,
):
    nx, ny, nz = g.shape[0], g.shape[1], g.shape[2]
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
            nstep = int((t1 - t0) / dt) + 1
            h = 0.5  # sample at the middle of each step
            for s in range(nstep):
                seg = dt
                if s == nstep - 1:
                    seg = (t1 - t0) - (nstep - 1) * dt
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
                    continue
                fx = v0 - i
                fy = v1 - j
                fz = v2 - k
                w000 = (1 - fx) * (1 - fy) * (1 - fz)
                w001 = (1 - fx) * (1 - fy) * fz
                w010 = (1 - fx) * fy * (1 - fz)
                w011 = (1 - fx) * fy * fz
                w100 = fx * (1 - fy) * (1 - fz)
                w101 = fx * (1 - fy) * fz
                w110 = fx * fy * (1 - fz)
                w111 = fx * fy * fz
                c000 = g[i, j, k]
                c001 = g[i, j, k + 1]
                c010 = g[i, j + 1, k]
                c011 = g[i, j + 1, k + 1]
                c100 = g[i + 1, j, k]
                c101 = g[i + 1, j, k + 1]
                c110 = g[i + 1, j + 1, k]
                c111 = g[i + 1, j + 1, k + 1]
                a = (w000 * c000[0] + w001 * c001[0] + w010 * c010[0] + w011 * c011[0]
                     + w100 * c100[0] + w101 * c101[0] + w110 * c110[0] + w111 * c111[0])
                r = (w000 * c000[1] + w001 * c001[1] + w010 * c010[1] + w011 * c011[1]
                     + w100 * c100[1] + w101 * c101[1] + w110 * c110[1] + w111 * c111[1])
                gg = (w000 * c000[2] + w001 * c001[2] + w010 * c010[2] + w011 * c011[2]
                      + w100 * c100[2] + w101 * c101[2] + w110 * c110[2] + w111 * c111[2])
                b = (w000 * c000[3] + w001 * c001[3] + w010 * c010[3] + w011 * c011[3]
                     + w100 * c100[3] + w101 * c101[3] + w110 * c110[3] + w111 * c111[3])
                if a <= 0.0 and r <= 0.0 and gg <= 0.0 and b <= 0.0:
                    continue
                tau = extinction * a * seg
                if tau > 1e-6:
                    alpha = 1.0 - math.exp(-tau)
                    ew = tr * seg * alpha / tau
                else:
                    alpha = tau
                    ew = tr * seg
                er += ew * r
                eg += ew * gg
                eb += ew * b
                sa = tr * alpha
                sr += sa * smoke[0]
                sg += sa * smoke[1]
                sb += sa * smoke[2]
                tr *= 1.0 - alpha
                if tr < 1e-3:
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


def march(g, grid, box_lo, box_hi, camera, step: float, extinction: float, smoke, clip_ground: bool):
    """Ray-march the shaded grid ``g`` (nx, ny, nz, 4) float32.

    ``box_lo`` / ``box_hi`` (3,) bound the region worth marching (world
    coordinates).  Returns ``(emitted (H,W,3) f32 linear, scattered (H,W,3)
    f32 display, transmittance (H,W) f32)``.
    """
    return _march_kernel(
        g,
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
