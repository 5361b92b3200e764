"""Explosion sources (§6): flame particles emitted uniformly in a ball over a time window.

**[choice]** A source has a centre, a radius, a start time, a duration (uniform emission rate),
a count, a temperature, a mass and an initial velocity. Emission is seeded through the
simulation's random generator, so the same scene and seed give the same run.
"""

from __future__ import annotations

import math

import numpy as np

from .particles import FLAME, Particles
from .physics.terms import radius_from_temperature


class FlameSource:
    """One `[[explosion]]` entry and how many of its flames are out."""

    def __init__(self, spec):
        self.spec = spec
        self.emitted = 0

    def due(self, time: float) -> int:
        """Flames that should have been emitted by `time` (uniform rate over the window)."""
        s = self.spec
        frac = min(max((time - s.start) / s.duration, 0.0), 1.0)
        return min(s.count, int(math.floor(s.count * frac + 1e-9)))

    def emit(self, p: Particles, time: float, rng: np.random.Generator, k: float) -> int:
        """Append the flames due by `time`; returns how many were added."""
        m = self.due(time) - self.emitted
        if m <= 0:
            return 0
        s = self.spec
        direction = rng.normal(size=(m, 3))
        direction /= np.linalg.norm(direction, axis=1, keepdims=True)
        dist = s.radius * np.cbrt(rng.random(m))
        position = np.asarray(s.position) + direction * dist[:, None]
        p.add(position, velocity=np.asarray(s.velocity), temperature=s.temperature, mass=s.mass,
              radius=radius_from_temperature(s.mass, s.temperature, k), kind=FLAME)
        self.emitted += m
        return m
