"""The adaptive time step (SPEC §3) and the per-particle integrator.

`dt = min(dt_max, cfl r_air / v_max, c_acc sqrt(r_air / a_max), c_stiff min_i sqrt(m_i / K_i),
c_wall min_i d_b,i / u_n,i)`, then clipped so that steps land exactly on frame times. The last
limit ([choice]) keeps a particle moving toward a wall plane (`u_n` toward it, `d_b` away from
it) from covering more than `c_wall` of the gap in one step, so that the wall support
(`physics.terms.wall_support`), whose push grows without bound at the plane, can stop it.
Integration is semi-implicit Euler: `u += a dt; x += u dt; T += Tdot dt` for fluid, fixed
velocity for pending inflow particles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from .particles import WALL
from .physics.terms import WALL_GAP_MIN


@dataclass(frozen=True)
class StepLimits:
    """The four limits of one step, each in seconds (inf when it does not bind)."""

    dt_max: float
    speed: float
    acceleration: float
    stiffness: float
    wall: float

    def binding(self) -> tuple[float, str]:
        """(dt, name of the limit that sets it)."""
        return min((v, k) for k, v in self.__dict__.items())


@njit(cache=True)
def _maxima(pos, vel, acc, mass, radius, stiffness, kind, pending, n, box, open_face):
    """(max |u| over fluid, max |a| over non-pending fluid, min m/K over those with K > 0,
    min d_b / u_n over non-pending fluid moving toward a wall face).

    One serial pass: it is memory-bound, and a parallel launch costs more than it saves."""
    v2 = 0.0
    a2 = 0.0
    mk = np.inf
    gap_time = np.inf
    for i in range(n):
        if kind[i] == WALL:
            continue
        v2 = max(v2, vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2)
        if pending[i]:
            continue
        a2 = max(a2, acc[i, 0] ** 2 + acc[i, 1] ** 2 + acc[i, 2] ** 2)
        if stiffness[i] > 0.0:
            mk = min(mk, mass[i] / stiffness[i])
        for face in range(6):
            if open_face[face]:
                continue
            axis = face // 2
            if face % 2 == 0:
                d_b = pos[i, axis]
                u_n = -vel[i, axis]
            else:
                d_b = box[axis] - pos[i, axis]
                u_n = vel[i, axis]
            if u_n > 0.0:
                gap_time = min(gap_time, max(d_b, WALL_GAP_MIN * radius[i]) / u_n)
    return math.sqrt(v2), math.sqrt(a2), mk, gap_time


def step_limits(p, acc, stiffness, r_air: float, t, box, open_face) -> StepLimits:
    """The five limits for the current state (`t` is the `[time]` table; `open_face` says
    which faces are open, the others are walls)."""
    v_max, a_max, mk, gap_time = _maxima(p.position, p.velocity, acc, p.mass, p.radius, stiffness,
                                         p.kind, p.pending, p.n, np.asarray(box, np.float64),
                                         np.asarray(open_face, np.bool_))
    return StepLimits(
        dt_max=t.dt_max,
        speed=t.cfl * r_air / v_max if v_max > 0 else math.inf,
        acceleration=t.c_acc * math.sqrt(r_air / a_max) if a_max > 0 else math.inf,
        stiffness=t.c_stiff * math.sqrt(mk) if math.isfinite(mk) else math.inf,
        wall=t.c_wall * gap_time,
    )


def clip_to_frame(time: float, dt: float, next_frame_time: float) -> tuple[float, bool]:
    """Clip `dt` so the step lands on the next frame time; avoid a sliver step before it.

    Returns (dt, lands_on_frame)."""
    remaining = next_frame_time - time
    if dt >= remaining * (1.0 - 1e-12):
        return remaining, True
    if dt > 0.8 * remaining:  # two balanced steps instead of one long and one sliver
        return 0.5 * remaining, False
    return dt, False


@njit(parallel=True, cache=True)
def integrate(pos, vel, temp, acc, tdot, kind, pending, n, dt, T_a):
    """Semi-implicit Euler for fluid; pending particles keep their velocity; walls stay."""
    for i in prange(n):
        if kind[i] == WALL:
            continue
        if not pending[i]:
            for a in range(3):
                vel[i, a] += acc[i, a] * dt
            temp[i] = max(temp[i] + tdot[i] * dt, T_a)
        for a in range(3):
            pos[i, a] += vel[i, a] * dt
