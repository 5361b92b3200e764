"""The adaptive time step (SPEC §3) and the per-particle integrator.

`dt = min(dt_max, cfl r_air / v_max, c_acc sqrt(r_air / a_max), c_stiff min_i sqrt(m_i / K_i))`;
frames fall between steps (`Simulation.frame_particles`). Integration is semi-implicit Euler:
`u += a dt; x += u dt; T += Tdot dt` for fluid, fixed velocity for pending inflow particles,
with the wall support (`physics.terms.wall_support_step`) taken implicitly, so that it needs
no limit of its own and no fluid particle reaches a wall plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from .particles import WALL
from .physics.terms import wall_support_step


@dataclass(frozen=True)
class StepLimits:
    """The four limits of one step, each in seconds (inf when it does not bind)."""

    dt_max: float
    speed: float
    acceleration: float
    stiffness: float

    def binding(self) -> tuple[float, str]:
        """(dt, name of the limit that sets it)."""
        return min((v, k) for k, v in self.__dict__.items())


@njit(cache=True)
def _maxima(vel, acc, mass, stiffness, kind, pending, n):
    """(max |u| over fluid, max |a| over non-pending fluid, min m/K over those with K > 0).

    One serial pass: it is memory-bound, and a parallel launch costs more than it saves."""
    v2 = 0.0
    a2 = 0.0
    mk = np.inf
    for i in range(n):
        if kind[i] == WALL:
            continue
        v2 = max(v2, vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2)
        if pending[i]:
            continue
        a2 = max(a2, acc[i, 0] ** 2 + acc[i, 1] ** 2 + acc[i, 2] ** 2)
        if stiffness[i] > 0.0:
            mk = min(mk, mass[i] / stiffness[i])
    return math.sqrt(v2), math.sqrt(a2), mk


def step_limits(p, acc, stiffness, r_air: float, t) -> StepLimits:
    """The four limits of SPEC §3 for the current state (`t` is the `[time]` table)."""
    v_max, a_max, mk = _maxima(p.velocity, acc, p.mass, stiffness, p.kind, p.pending, p.n)
    return StepLimits(
        dt_max=t.dt_max,
        speed=t.cfl * r_air / v_max if v_max > 0 else math.inf,
        acceleration=t.c_acc * math.sqrt(r_air / a_max) if a_max > 0 else math.inf,
        stiffness=t.c_stiff * math.sqrt(mk) if math.isfinite(mk) else math.inf,
    )


@njit(parallel=True, cache=True)
def integrate(pos, vel, temp, acc, tdot, kind, pending, n, dt, T_a, mass, radius, box,
              wall_face, c_int):
    """Semi-implicit Euler for fluid; pending particles keep their velocity; walls stay.

    Along the normal of each face with `wall_face` (the scene's walls) a fluid particle's step ends
    where `wall_support_step` puts it; returns the total force that took on the gas (x, y, z,
    for the log's wall impulse). Pending inflow particles feel nothing else, but they too are kept
    out of the walls: one that the upwind rule sent in toward the floor near an edge slides
    along it."""
    support_x = 0.0
    support_y = 0.0
    support_z = 0.0
    for i in prange(n):
        if kind[i] == WALL:
            continue
        if not pending[i]:
            for a in range(3):
                vel[i, a] += acc[i, a] * dt
            temp[i] = max(temp[i] + tdot[i] * dt, T_a)
        for a in range(3):
            pos[i, a] += vel[i, a] * dt
        k = c_int * dt * dt / mass[i]
        for face in range(6):
            if not wall_face[face]:
                continue
            axis = face // 2
            inward = 1.0 if face % 2 == 0 else -1.0
            plane = 0.0 if face % 2 == 0 else box[axis]
            d_b = inward * (pos[i, axis] - plane)
            end = wall_support_step(d_b, radius[i], k)
            if end != d_b:
                pos[i, axis] = plane + inward * end
                dv = inward * (end - d_b) / dt
                vel[i, axis] += dv
                push = mass[i] * dv / dt
                if axis == 0:
                    support_x += push
                elif axis == 1:
                    support_y += push
                else:
                    support_z += push
    return support_x, support_y, support_z

