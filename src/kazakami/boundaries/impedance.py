"""The outside air's answer at the open faces of the "farfield" upwind variant (issue 13).

An open face holds a fixed pressure, so a flow through it meets no resistance. An explosion's
push then leaves the box too easily (flames with it), and the momentum the push gives the box
stays, because upwind inflow copies it back in: the box becomes a wind tunnel. Air outside
would answer a flow through the face with its acoustic pressure `rho c (u_n - u_far,n)`, the
plane-wave impedance of a non-reflecting boundary, against the far-field wind `air.velocity`:
`terms.face_impedance`, spread over the first layer of particles. A wind at the far-field
speed passes freely. Hot gas leaving through the top face (y+) under buoyancy is left alone:
its buoyancy carries it on outside, where the still air of this model is not what it meets.
docs/upwind.md gives the measurements that chose it and its factor.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..particles import WALL
from ..physics.terms import face_impedance

TOP = 3  # y+, the face buoyant gas rises through


@njit(parallel=True, cache=True)
def add_face_impedance(position, velocity, temperature, kind, pending, n, box, faces, u_far,
                       spacing, c_sound, free_rise, T_a, acc):
    """Add `terms.face_impedance` of each face with `faces[f]` to `acc`, in place, for
    non-pending fluid particles, with `u_n` the inward velocity relative to `u_far`. With
    `free_rise`, gas hotter than `T_a` gets nothing from the top face."""
    for p in prange(n):
        if kind[p] == WALL or pending[p]:
            continue
        for f in range(6):
            if not faces[f] or (free_rise and f == TOP and temperature[p] > T_a):
                continue
            a = f // 2
            sign = 1.0 if f % 2 == 0 else -1.0
            d_b = position[p, a] if f % 2 == 0 else box[a] - position[p, a]
            u_n = sign * (velocity[p, a] - u_far[a])
            acc[p, a] += sign * face_impedance(u_n, d_b, spacing, c_sound)


class FaceImpedance:
    """The faces that answer, and the constants of their push."""

    def __init__(self, faces, box, spacing: float, c_sound: float, wind, free_rise: bool,
                 T_a: float):
        self.faces = np.zeros(6, np.bool_)
        self.faces[list(faces)] = True
        self.box = np.asarray(box, np.float64)
        self.u_far = np.asarray(wind, np.float64)
        self.spacing, self.c_sound = float(spacing), float(c_sound)
        self.free_rise, self.T_a = bool(free_rise), float(T_a)

    def add_to(self, particles, acc) -> None:
        """Add the faces' push to `acc` (rows [0, n) of the particles)."""
        p = particles
        add_face_impedance(p.position, p.velocity, p.temperature, p.kind, p.pending, p.n,
                           self.box, self.faces, self.u_far, self.spacing, self.c_sound,
                           self.free_rise, self.T_a, acc)
