"""The boundary interface (DESIGN step 8).

A rule is an object made from the scene for the faces that carry it; once per step, after the
integration, its `apply(ctx)` reads the state and the pair-pass results through a `StepContext`
and asks the context to delete or add particles. The context keeps indices stable during the
stage (deletions are marked and applied once at the end; additions are appended), counts
events per face for the log, and enforces the fluid cap of the inflow rules.

A rule that acts at other stages of the step says so through the hooks of `BoundaryRule`, which
do nothing by default; `Simulation` calls every rule's hooks and names none of them:
- `needs_initial_pass(particles)` and `start(ctx)`: once at t = 0 (not on resume), with the pair
  pass of the initial state when some rule needs it (a `StartContext`);
- `before_integrate(particles, dt)`: after the step's dt is known, before the integration;
- `support`: whether the integrator takes the wall support on the rule's faces;
- `state()` and `restore(meta)`: what the rule keeps between steps, in the checkpoint's metadata.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit, prange

from ..faces import FACE_NAMES
from ..particles import AIR, FLAME, NO_FACE, WALL, Particles


@dataclass
class StepEvents:
    """Per-step event counts, written to the log."""

    outflow: np.ndarray = field(default_factory=lambda: np.zeros(6, np.int64))
    inflow: np.ndarray = field(default_factory=lambda: np.zeros(6, np.int64))
    wall_corrections: int = 0


@njit(parallel=True, cache=True)
def _near_faces(pos, n, box, reach, out):
    for i in prange(n):
        near = False
        for a in range(3):
            if pos[i, a] < reach or box[a] - pos[i, a] < reach:
                near = True
        out[i] = near


def near_faces(position: np.ndarray, box, reach: float) -> np.ndarray:
    """Rows of points closer than `reach` to any face of the box, or outside it."""
    mask = np.empty(len(position), np.bool_)
    _near_faces(position, len(position), np.asarray(box, np.float64), float(reach), mask)
    return np.flatnonzero(mask)


class StepContext:
    """What a boundary rule sees and may change during one step's boundary stage."""

    def __init__(self, particles: Particles, pair, box, rng: np.random.Generator,
                 n_air_init: int, r_air: float, air_mass: float, T_a: float, time: float, dt: float,
                 reach: float | None = None):
        self.particles = particles
        self.pair = pair  # rows [0, n_start) hold this step's pair-pass results
        self.box = np.asarray(box, np.float64)
        self.rng = rng
        self.n_air_init = n_air_init
        self.r_air = r_air
        self.air_mass = air_mass
        self.T_a = T_a
        self.time = time
        self.dt = dt
        self.n_start = particles.n
        self.doomed = np.zeros(particles.n, bool)
        self.events = StepEvents()
        kind = particles.kind
        self.n_fluid = int(np.count_nonzero(kind != WALL))  # pending included
        self.r_max = float(particles.radius.max()) if particles.n else r_air
        self.reach = 6.0 * self.r_max if reach is None else reach
        self._near = None
        self._outside = None

    @property
    def outside(self) -> np.ndarray:
        """Rows of [0, n_start) outside the box (`d_b < 0` on some face): all that wall safety
        and outflow can act on, usually a few hundred rows."""
        if self._outside is None:
            self._outside = near_faces(self.particles.position[: self.n_start], self.box, 0.0)
        return self._outside

    @property
    def near(self) -> np.ndarray:
        """Rows of [0, n_start) within `reach` of a face or outside the box: the thin shell in
        which the inflow rules look for candidates (instead of the whole domain)."""
        if self._near is None:
            self._near = near_faces(self.particles.position[: self.n_start], self.box, self.reach)
        return self._near

    # -- queries ----------------------------------------------------------------------------
    def room(self, cap: float = 1.0) -> int:
        """How many more fluid particles the cap `N_fluid + N_pending <= cap N_air_init`
        allows (`cap` = 1 is the paper's §5.3)."""
        return max(0, int(cap * self.n_air_init) - self.n_fluid)

    # -- changes ----------------------------------------------------------------------------
    def delete(self, rows: np.ndarray, face: int | None = None, count_outflow: bool = True) -> None:
        rows = np.asarray(rows, np.int64)
        rows = rows[~self.doomed[rows]]
        if len(rows) == 0:
            return
        self.doomed[rows] = True
        self.n_fluid -= int(np.count_nonzero(self.particles.kind[rows] != WALL))
        if face is not None and count_outflow:
            self.events.outflow[face] += len(rows)

    def add_inflow(self, face: int, position, velocity, temperature=None) -> slice:
        """Append pending inflow air particles entering through `face` (§4.4)."""
        position = np.asarray(position, np.float64).reshape(-1, 3)
        m = len(position)
        T = self.T_a if temperature is None else temperature
        rows = self.particles.add(position, velocity=velocity, temperature=T, mass=self.air_mass,
                                  radius=self.r_air, kind=AIR, pending=True, inflow_face=face)
        if self.particles.n > len(self.doomed):
            grown = np.zeros(self.particles.n, bool)
            grown[: len(self.doomed)] = self.doomed
            self.doomed = grown
        self.n_fluid += m
        self.events.inflow[face] += m
        return rows

    def finish(self) -> None:
        """Apply the deletions marked during the stage."""
        self.particles.remove(self.doomed[: self.particles.n])


@dataclass
class StartContext:
    """What a rule sees at t = 0: the initial particles and, when a rule asked for it
    (`needs_initial_pass`), the pair pass of that state (None otherwise)."""

    particles: Particles
    pair: object | None = None


class BoundaryRule:
    """Base class: one rule for the faces that carry it. Subclasses set `name` and `order`
    (rules run by ascending order: wall safety, outflow and periodic re-entry, fixed inflow,
    upwind inflow), implement `apply` and override the hooks of the stages they act in."""

    name = "rule"
    order = 0
    reach_factor = 2.0  # the rule looks at particles within this many radii of its faces
    support = False  # the integrator takes the wall support on its faces (`timestep.integrate`)

    def __init__(self, faces: list[int], scene, lattice):
        self.faces = list(faces)
        self.scene = scene
        self.lattice = lattice

    def needs_initial_pass(self, particles: Particles) -> bool:
        """Whether `start` needs the pair pass of the initial state."""
        return False

    def start(self, ctx: StartContext) -> None:
        """Once at t = 0, before the first step (a resumed run restores `state()` instead)."""

    def before_integrate(self, particles: Particles, dt: float) -> None:
        """Each step, once dt is known, before the integration."""

    def apply(self, ctx: StepContext) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def state(self) -> dict:
        """What the rule keeps between steps, as checkpoint metadata keys (JSON values)."""
        return {}

    def restore(self, meta: dict) -> None:
        """Take back what `state()` wrote, from a checkpoint's metadata."""

    def describe(self) -> str:
        return f"{self.name} on {', '.join(FACE_NAMES[f] for f in self.faces)}"


__all__ = ["AIR", "FLAME", "NO_FACE", "WALL", "BoundaryRule", "StartContext", "StepContext",
           "StepEvents"]
