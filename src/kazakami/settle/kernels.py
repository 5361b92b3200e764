"""Compiled kernels of the settle's minimiser: Verlet neighbour lists, the conservative
acceleration, and the fused FIRE update.

The acceleration is the conservative part of the pair pass (`kazakami.physics.pair_pass` with
`c_vis = c_con = 0`): repulsion `c_int w_ij` along `x_i - x_j` (eq. 9) plus the continuous
open-face support (SPEC §5), built from the same pair terms (`kazakami.physics.terms`). A
minimiser evaluates it thousands of times while particles move little, so it uses a neighbour
list with a skin instead of the pair pass's cell search and computes nothing else;
`tests/test_settle.py` checks it against the pair pass.

Rows `[0, n_move)` of `pos` are the movable particles; the rows after them (ghost copies and
fixed particles) only push. Every sum over particles is taken per fixed-size block and the
blocks are added in order, so results do not depend on the number of threads.
"""

from __future__ import annotations

import math

from numba import njit, prange

from ..faces import axis_of, distance_to_face, inward
from ..physics.terms import open_face_support, repulsion, wall_push, weight

BLOCK = 4096  # rows per partial sum


@njit(parallel=True, cache=True)
def cell_keys(pos, n, origin, h, dims, keys):
    """Cell index (x-major) of the first `n` rows of `pos`, clamped into the grid."""
    for i in prange(n):
        cx = min(max(int(math.floor((pos[i, 0] - origin[0]) / h)), 0), dims[0] - 1)
        cy = min(max(int(math.floor((pos[i, 1] - origin[1]) / h)), 0), dims[1] - 1)
        cz = min(max(int(math.floor((pos[i, 2] - origin[2]) / h)), 0), dims[2] - 1)
        keys[i] = (cx * dims[1] + cy) * dims[2] + cz


@njit(parallel=True, cache=True)
def neighbour_table(pos, n_move, origin, h, dims, start, items, rc2, nbr, cnt):
    """Rows within `sqrt(rc2)` of each movable row `i`: `nbr[i, :cnt[i]]`, from the cell list
    `start`/`items` of cell size `h`. Returns the largest count; a count above the table's
    width means the table was too narrow (entries past it are dropped)."""
    width = nbr.shape[1]
    reach = int(math.ceil(math.sqrt(rc2) / h))
    worst = 0
    for i in prange(n_move):
        xi = pos[i, 0]
        yi = pos[i, 1]
        zi = pos[i, 2]
        cx = min(max(int(math.floor((xi - origin[0]) / h)), 0), dims[0] - 1)
        cy = min(max(int(math.floor((yi - origin[1]) / h)), 0), dims[1] - 1)
        cz = min(max(int(math.floor((zi - origin[2]) / h)), 0), dims[2] - 1)
        k = 0
        for ax in range(max(cx - reach, 0), min(cx + reach, dims[0] - 1) + 1):
            for ay in range(max(cy - reach, 0), min(cy + reach, dims[1] - 1) + 1):
                row = (ax * dims[1] + ay) * dims[2]
                for t in range(start[row + max(cz - reach, 0)],
                               start[row + min(cz + reach, dims[2] - 1) + 1]):
                    j = items[t]
                    if j == i:
                        continue
                    dx = xi - pos[j, 0]
                    dy = yi - pos[j, 1]
                    dz = zi - pos[j, 2]
                    if dx * dx + dy * dy + dz * dz < rc2:
                        if k < width:
                            nbr[i, k] = j
                        k += 1
        cnt[i] = k
        worst = max(worst, k)
    return worst


@njit(inline="always", cache=True)
def _acceleration(pos, i, nbr, cnt, R, c_int, c_dis, wkind, box, open_face, wall_face):
    """Force on movable row `i` (see `accelerations`)."""
    R2 = R * R
    r = 0.5 * R
    xi = pos[i, 0]
    yi = pos[i, 1]
    zi = pos[i, 2]
    fx = 0.0
    fy = 0.0
    fz = 0.0
    for k in range(cnt[i]):
        j = nbr[i, k]
        dx = xi - pos[j, 0]
        dy = yi - pos[j, 1]
        dz = zi - pos[j, 2]
        d2 = dx * dx + dy * dy + dz * dz
        if d2 >= R2:
            continue
        d = math.sqrt(d2)
        if d > 0.0:
            f = repulsion(c_int, weight(d, R, wkind), d) / d
            fx += f * dx
            fy += f * dy
            fz += f * dz
    vfx, vfy, vfz, _, _ = open_face_support(pos, i, r, box, open_face, c_dis, c_int, wkind)
    for face in range(6):  # the wall support (its energy is part of what FIRE minimises)
        if wall_face[face]:
            axis = axis_of(face)
            push = inward(face) * wall_push(distance_to_face(pos[i, axis], face, box), r, c_int)
            if axis == 0:
                vfx += push
            elif axis == 1:
                vfy += push
            else:
                vfz += push
    return fx + vfx, fy + vfy, fz + vfz


@njit(parallel=True, cache=True)
def accelerations(pos, n_move, nbr, cnt, alive, v, R, inv_m, c_int, c_dis, wkind, box, open_face,
                  wall_face, acc, sums):
    """Conservative acceleration of the movable rows: pair repulsion within `R = 2 r` plus one
    virtual neighbour per open face at `min(d_b, 0) - 2 r c_dis` (SPEC §5 [choice, continuity])
    plus the wall support of each face with `wall_face` (neither open nor periodic).
    Rows with `alive[i] == 0` (deleted, parked far away until the next rebuild) get zero.

    Also FIRE's sums per block of rows: sums[b] = (a·v, v·v, a·a, max |a|^2)."""
    nb = (n_move + BLOCK - 1) // BLOCK
    for b in prange(nb):
        p = 0.0
        vv = 0.0
        aa = 0.0
        am = 0.0
        for i in range(b * BLOCK, min((b + 1) * BLOCK, n_move)):
            if not alive[i]:
                acc[i, 0] = 0.0
                acc[i, 1] = 0.0
                acc[i, 2] = 0.0
                continue
            fx, fy, fz = _acceleration(pos, i, nbr, cnt, R, c_int, c_dis, wkind, box, open_face,
                                       wall_face)
            ax = fx * inv_m
            ay = fy * inv_m
            az = fz * inv_m
            acc[i, 0] = ax
            acc[i, 1] = ay
            acc[i, 2] = az
            p += ax * v[i, 0] + ay * v[i, 1] + az * v[i, 2]
            vv += v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1] + v[i, 2] * v[i, 2]
            a2 = ax * ax + ay * ay + az * az
            aa += a2
            am = max(am, a2)
        sums[b, 0] = p
        sums[b, 1] = vv
        sums[b, 2] = aa
        sums[b, 3] = am


@njit(parallel=True, cache=True)
def fire_step(x, v, acc, alive, n, dt, restart, keep_v, mix_a, max_step, x_ref, box, open_face, r,
              park, out):
    """One FIRE step on rows [0, n): on `restart` go back half a step and stop; then
    `v = keep_v (v + dt a) + mix_a a` (a particle's velocity scaled down so that it moves at
    most `max_step`) and `x += dt v`. A row that leaves an open face by more than `r` is deleted:
    marked dead and parked at `park`, out of everyone's reach. Per block: out[b] = (max
    displacement^2 since `x_ref`, number of rows deleted)."""
    nb = (n + BLOCK - 1) // BLOCK
    for b in prange(nb):
        dmax = 0.0
        gone = 0.0
        for i in range(b * BLOCK, min((b + 1) * BLOCK, n)):
            if not alive[i]:
                continue
            v0 = v[i, 0]
            v1 = v[i, 1]
            v2 = v[i, 2]
            if restart:
                x[i, 0] -= 0.5 * dt * v0
                x[i, 1] -= 0.5 * dt * v1
                x[i, 2] -= 0.5 * dt * v2
                v0 = 0.0
                v1 = 0.0
                v2 = 0.0
            v0 = keep_v * (v0 + dt * acc[i, 0]) + mix_a * acc[i, 0]
            v1 = keep_v * (v1 + dt * acc[i, 1]) + mix_a * acc[i, 1]
            v2 = keep_v * (v2 + dt * acc[i, 2]) + mix_a * acc[i, 2]
            step = dt * math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
            if step > max_step:
                scale = max_step / step
                v0 *= scale
                v1 *= scale
                v2 *= scale
            v[i, 0] = v0
            v[i, 1] = v1
            v[i, 2] = v2
            x[i, 0] += dt * v0
            x[i, 1] += dt * v1
            x[i, 2] += dt * v2
            d0 = x[i, 0] - x_ref[i, 0]
            d1 = x[i, 1] - x_ref[i, 1]
            dd = x[i, 2] - x_ref[i, 2]
            d2 = d0 * d0 + d1 * d1 + dd * dd
            dmax = max(dmax, d2)
            for face in range(6):
                if open_face[face]:
                    d_b = distance_to_face(x[i, axis_of(face)], face, box)
                    if d_b < -r:
                        gone += 1.0
                        alive[i] = 0
                        v[i, 0] = 0.0
                        v[i, 1] = 0.0
                        v[i, 2] = 0.0
                        x[i, 0] = park[0]
                        x[i, 1] = park[1]
                        x[i, 2] = park[2]
                        x_ref[i, 0] = park[0]
                        x_ref[i, 1] = park[1]
                        x_ref[i, 2] = park[2]
                        break
        out[b, 0] = dmax
        out[b, 1] = gone


@njit(parallel=True, cache=True)
def copy_ghosts(pos, n_move, src, shift):
    """Ghost rows `n_move + k` follow their movable source row `src[k]`, shifted by `shift[k]`."""
    for k in prange(len(src)):
        s = src[k]
        for c in range(3):
            pos[n_move + k, c] = pos[s, c] + shift[k, c]
