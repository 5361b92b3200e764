"""Slow, obvious references for the fast kernels (all pairs, plain Python loops over numpy)."""

from __future__ import annotations

import numpy as np

from kazakami.particles import WALL


def _w(d, R, mps):
    if d >= R:
        return 0.0, 0.0
    if mps:
        return R / d - 1.0, R / d**2
    return 1.0 - d / R, 1.0 / R


def pair_pass_reference(pos, vel, temp, mass, radius, kind, pending, box, open_face, c_dis,
                        c_int, c_vis, c_con, mps=False):
    """All-pairs version of `kazakami.physics.pair_pass` (same outputs, same definitions), and
    `wall_force`, the walls' total force on the gas: the repulsion of each wall neighbour and
    the viscous drag of the walls at rest, `-c_vis u_i sum_wall w_ij / sum_j w_ij`."""
    n = len(pos)
    acc = np.zeros((n, 3))
    tdot = np.zeros(n)
    rho = np.zeros(n)
    K = np.zeros(n)
    uavg = vel.copy()
    wall_force = np.zeros(3)
    for i in range(n):
        if kind[i] == WALL or pending[i]:
            continue
        f = np.zeros(3)
        visc = np.zeros(3)
        usum = vel[i].copy()
        wsum = 0.0
        w_wall = 0.0
        for j in range(n):
            if j == i:
                continue
            dx = pos[i] - pos[j]
            d = float(np.sqrt(dx @ dx))
            R = radius[i] + radius[j]
            if d >= R:
                continue
            w, slope = _w(d, R, mps)
            f += c_int * w * dx / d
            visc += w * (vel[j] - vel[i])
            usum += w * vel[j]
            wsum += w
            K[i] += c_int * slope
            if kind[j] != WALL:
                tdot[i] += c_con * w * (temp[j] - temp[i])
            else:
                wall_force += c_int * w * dx / d
                w_wall += w
        for face in range(6):
            if not open_face[face]:
                continue
            axis, lower = face // 2, face % 2 == 0
            d_b = pos[i, axis] if lower else box[axis] - pos[i, axis]
            d = 2 * radius[i] * c_dis + max(d_b, 0.0)
            w, slope = _w(d, 2 * radius[i], mps)
            if w <= 0:
                continue
            normal = np.zeros(3)
            normal[axis] = 1.0 if lower else -1.0
            f += c_int * w * normal
            usum += w * vel[i]
            wsum += w
            K[i] += c_int * slope
        if wsum > 0:
            f += c_vis * visc / wsum
            wall_force -= c_vis * w_wall / wsum * vel[i]
        acc[i] = f / mass[i]
        rho[i] = wsum
        uavg[i] = usum / (1 + wsum)
    return dict(acc=acc, tdot=tdot, density=rho, stiffness=K, u_avg=uavg, wall_force=wall_force)
