"""Explosion sources (§6): `count` flame particles made over a time window at a uniform rate.

The paper only says that flames are "generated continuously" near the floor. **[choice]** A
source has a centre, a radius, a start time, a duration, a count, a temperature, a mass, an
initial velocity and a mode (`[[explosion]] mode`):

- `"ignite"` (default): the source turns the air nearest to its centre into flames, inside its
  ball first and then outward (a flame front that eats into the air), and each new flame heats
  from the air's temperature to the source's over `ignition_time` seconds. A flame takes the
  place of an air particle, so it lands in no neighbour's range deeper than the atmosphere's own
  overlap, and its growth pushes the gas aside gradually instead of in one kick.
- `"insert"`: each new flame is added at a uniformly random point of the ball, at the source's
  temperature at once, on top of the air already there. The overlap energy of one such flame is
  several times its kinetic energy, so the emission is a blast (docs/model.md measures it).

Either way a flame gets the source's velocity, mass and (in the end) temperature, and exactly
`count` flames are made: those due by the start of each step are made then. With `drive =
"jet"` the source also sets the velocity of all the gas inside its ball (air and flames, not
pending inflow) to its own at the start of every step of its window: a nozzle that feeds the
flow with momentum for as long as the source lasts, where a flame's own velocity is spent
within a second on the air it pushes (docs/reproduction.md, Fig. 9). Emission is seeded
through the simulation's random generator, so the same scene and seed give the same run.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .particles import AIR, FLAME, WALL, Particles
from .physics.terms import radius_from_temperature


@njit(parallel=True, cache=True)
def _squared_distances(pos, kind, pending, n, centre, out):
    """`|x - centre|^2` for non-pending air rows, inf for the others."""
    for i in prange(n):
        if kind[i] == AIR and not pending[i]:
            dx = pos[i, 0] - centre[0]
            dy = pos[i, 1] - centre[1]
            dz = pos[i, 2] - centre[2]
            out[i] = dx * dx + dy * dy + dz * dz
        else:
            out[i] = np.inf


@njit(parallel=True, cache=True)
def _set_velocity_in_ball(pos, vel, kind, pending, n, centre, radius, velocity):
    """`vel = velocity` for the non-pending fluid rows within `radius` of `centre`."""
    r2 = radius * radius
    for i in prange(n):
        if kind[i] == WALL or pending[i]:
            continue
        dx = pos[i, 0] - centre[0]
        dy = pos[i, 1] - centre[1]
        dz = pos[i, 2] - centre[2]
        if dx * dx + dy * dy + dz * dz <= r2:
            vel[i, 0] = velocity[0]
            vel[i, 1] = velocity[1]
            vel[i, 2] = velocity[2]


def nearest_air(p: Particles, centre, m: int) -> np.ndarray:
    """Rows of the `m` non-pending air particles nearest to `centre` (fewer if the box holds
    fewer), nearest first; ties go to the lower row, so the choice is deterministic."""
    d2 = np.empty(p.n)
    _squared_distances(p.position, p.kind, p.pending, p.n, np.asarray(centre, np.float64), d2)
    m = min(m, int(np.count_nonzero(np.isfinite(d2))))
    if m <= 0:
        return np.empty(0, np.int64)
    rows = np.argpartition(d2, m - 1)[:m] if m < p.n else np.arange(p.n)
    return rows[np.lexsort((rows, d2[rows]))]


class FlameSource:
    """One `[[explosion]]` entry and how many of its flames are out."""

    def __init__(self, spec):
        self.spec = spec
        self.emitted = 0

    def due(self, time: float) -> int:
        """Flames that should have been made by `time` (uniform rate over the window)."""
        s = self.spec
        frac = min(max((time - s.start) / s.duration, 0.0), 1.0)
        return min(s.count, int(math.floor(s.count * frac + 1e-9)))

    def active(self, time: float) -> bool:
        """Whether `time` lies in the emission window [start, start + duration]."""
        s = self.spec
        return s.start <= time <= s.start + s.duration

    def emit(self, p: Particles, time: float, rng: np.random.Generator, k: float) -> int:
        """Make the flames due by `time` (by the source's mode), then drive the ball's gas if
        the source is a jet; returns how many flames were made."""
        m = self._make_flames(p, time, rng, k)
        if self.spec.drive == "jet" and self.active(time):
            s = self.spec
            _set_velocity_in_ball(p.position, p.velocity, p.kind, p.pending, p.n,
                                  np.asarray(s.position, np.float64), s.radius,
                                  np.asarray(s.velocity, np.float64))
        return m

    def _make_flames(self, p: Particles, time: float, rng: np.random.Generator,
                     k: float) -> int:
        m = self.due(time) - self.emitted
        if m <= 0:
            return 0
        made = self._ignite(p, m, k) if self.spec.mode == "ignite" else 0
        if made < m:  # "insert", or an atmosphere with too little air left to ignite
            self._insert(p, m - made, rng, k)
        self.emitted += m
        return m

    def _ignite(self, p: Particles, m: int, k: float) -> int:
        s = self.spec
        rows = nearest_air(p, s.position, m)
        p.kind[rows] = FLAME
        p.velocity[rows] = s.velocity
        p.mass[rows] = s.mass
        if s.ignition_time > 0.0:
            p.heat_target[rows] = s.temperature
            p.heat_rate[rows] = np.maximum(s.temperature - p.temperature[rows], 0.0) \
                / s.ignition_time
        else:
            p.temperature[rows] = s.temperature
        p.radius[rows] = radius_from_temperature(s.mass, p.temperature[rows], k)
        return len(rows)

    def _insert(self, p: Particles, m: int, rng: np.random.Generator, k: float) -> None:
        s = self.spec
        direction = rng.normal(size=(m, 3))
        direction /= np.linalg.norm(direction, axis=1, keepdims=True)
        dist = s.radius * np.cbrt(rng.random(m))
        position = np.asarray(s.position) + direction * dist[:, None]
        p.add(position, velocity=np.asarray(s.velocity), temperature=s.temperature, mass=s.mass,
              radius=radius_from_temperature(s.mass, s.temperature, k), kind=FLAME)
