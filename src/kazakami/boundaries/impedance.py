"""The outside air's answer at the open faces of the "farfield" upwind variant (issue 13).

An open face holds a fixed pressure, so a flow through it meets no resistance. An explosion's
push then leaves the box too easily (flames with it), and the momentum the push gives the box
stays, because upwind inflow copies it back in: the box becomes a wind tunnel. Air outside
would answer a flow through the face with its acoustic pressure `rho c (u_n - u_far,n)`, the
plane-wave impedance of a non-reflecting boundary, against the far-field wind `air.velocity`:
`terms.face_impedance_rate`, spread over the first layer of particles and integrated exactly
over each step (its rate times a step is several, where a force would overshoot or blow up).
A wind at the far-field speed passes freely. Hot gas is the explosion's own stream, and the
still air outside is not what it meets: rising through the top face (y+) under buoyancy it is
left alone (its buoyancy carries it on outside), and with `hot_exit = "any"` (the default) so
is hot gas leaving through any face faster than `v_min`, the speed above which the upwind
rule takes inward gas for a stream. Without that the face stops a lateral jet's flames in its
first layer and they are pushed back (issue 25: 0.39 of the flames near side 2 of Fig. 9(a)
moving back at the preview, against the reference's 0.18-0.23). Slower hot gas is still
answered: left free at any speed, the flames' lateral spread runs out through the side faces
and the box empties (docs/history/upwind.md).
docs/history/upwind.md gives the measurements that chose it and its factor.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..faces import axis_of, distance_to_face, inward
from ..particles import WALL
from ..physics.terms import face_impedance_decay

TOP = 3  # y+, the face buoyant gas rises through


@njit(parallel=True, cache=True)
def damp_at_faces(position, velocity, temperature, kind, pending, n, box, faces, u_far, spacing,
                  c_sound, free_rise, T_a, T_exit, v_exit, dt):
    """Relax the inward velocity relative to `u_far` of non-pending fluid particles near each
    face with `faces[f]` by `terms.face_impedance_decay` over `dt`, in place. With `free_rise`,
    gas hotter than `T_a` is left alone at the top face; gas hotter than `T_exit` is left
    alone at any face while it moves out faster than `v_exit` (relative to `u_far`)."""
    for p in prange(n):
        if kind[p] == WALL or pending[p]:
            continue
        for f in range(6):
            if not faces[f] or (free_rise and f == TOP and temperature[p] > T_a):
                continue
            a = axis_of(f)
            d_b = distance_to_face(position[p, a], f, box)
            if d_b >= spacing:
                continue
            if temperature[p] > T_exit and inward(f) * (velocity[p, a] - u_far[a]) < -v_exit:
                continue
            velocity[p, a] = u_far[a] + face_impedance_decay(velocity[p, a] - u_far[a], d_b,
                                                             spacing, c_sound, dt)


class FaceImpedance:
    """The faces that answer, and the constants of their push."""

    def __init__(self, faces, box, spacing: float, c_sound: float, wind, free_rise: bool,
                 T_a: float, T_exit: float = np.inf, v_exit: float = 0.0):
        self.faces = np.zeros(6, np.bool_)
        self.faces[list(faces)] = True
        self.box = np.asarray(box, np.float64)
        self.u_far = np.asarray(wind, np.float64)
        self.spacing, self.c_sound = float(spacing), float(c_sound)
        self.free_rise, self.T_a = bool(free_rise), float(T_a)
        self.T_exit, self.v_exit = float(T_exit), float(v_exit)

    def damp(self, particles, dt: float) -> None:
        """Apply the faces' push over a step of `dt` to the velocities (rows [0, n))."""
        p = particles
        damp_at_faces(p.position, p.velocity, p.temperature, p.kind, p.pending, p.n, self.box,
                      self.faces, self.u_far, self.spacing, self.c_sound, self.free_rise,
                      self.T_a, self.T_exit, self.v_exit, float(dt))
