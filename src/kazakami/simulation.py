"""The simulation: initial state and the time step as a recipe of named stages (running it into
an output folder is `kazakami.runner`'s).

One step (DESIGN "One step, as a recipe"):
1. emit      explosion sources add the flames due by now (§6)
2. radii     `r` from `T` (§3, eq. 7–8)
3. bin       sort particles into cell order (both grids of `kazakami.neighbors`)
4. pair pass repulsion, viscosity, conduction, density, stiffness, averaged velocity (§3)
5. particle  buoyancy and radiation, no neighbours (eq. 10, 12)
6. dt        the four limits of SPEC §3 (frames fall between steps: `frame_particles`)
7. integrate the face impedance of the "farfield" upwind rule, exactly over dt
             (`boundaries.impedance`); igniting flames heat up; semi-implicit Euler with the
             wall support taken implicitly; pending inflow particles coast and complete (§4.4)
8. boundary  each rule in order: wall safety, outflow / periodic, fixed inflow, upwind (§4, §5)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from .boundaries import StepContext, StepEvents, build_rules, complete_inflow, open_faces
from .boundaries.impedance import FaceImpedance
from .explosions import FlameSource
from .io.checkpoint import read_checkpoint
from .lattice import lattice_for
from .neighbors import bin_particles
from .particles import AIR, WALL, Particles
from .physics.pair_pass import PairResult, pair_pass
from .physics.particle_pass import add_ignition_heating, add_particle_terms, update_radii
from .physics.terms import WEIGHTS
from .scene.schema import Scene
from .stability import sound_speed
from .timestep import integrate, step_limits

SMALL_RADIUS_FACTOR = 1.1  # particles up to 1.1 r_air share the fine grid


@dataclass
class StepRecord:
    """What one step did, for the log."""

    step: int
    time: float
    dt: float
    dt_limit: str
    events: StepEvents
    frames: tuple = ()  # indices of the frames whose times this step passed
    counts: dict = field(default_factory=dict)  # n_air, n_flame, n_wall, n_pending after it
    v_max: float = 0.0
    kinetic_energy: float = 0.0
    wall_impulse: tuple = (0.0, 0.0, 0.0)  # the walls' push on the gas over the step, x y z


@dataclass
class SettleSummary:
    method: str = "none"
    iterations: int = 0
    removed: int = 0
    max_acceleration: float = 0.0
    seconds: float = 0.0
    cached: bool = False


JITTER_STREAM = 0x717E4  # the jitter's own random stream of the scene's seed


def jittered(position: np.ndarray, amplitude: float, seed: int) -> np.ndarray:
    """`position` displaced by a seeded uniform vector in [-amplitude, amplitude]^3. The
    starting air is otherwise the same for every seed (the lattice, or a settle
    that converges to the same crystal), so without it seeds give the same run and the spread
    between seeds, the noise floor of a comparison, cannot be measured."""
    if amplitude == 0 or len(position) == 0:
        return position
    gen = np.random.default_rng(np.random.SeedSequence([int(seed), JITTER_STREAM]))
    return position + gen.uniform(-amplitude, amplitude, position.shape)


def frame_count(scene: Scene) -> int:
    """Frames after frame 0 of a run of `scene`: the last lands on `round(duration * fps) / fps`."""
    return max(1, int(round(scene.scene.duration * scene.scene.fps)))


class Simulation:
    """A scene's particles and clock. `step()` advances one adaptive step; `kazakami.run(sim,
    out)` writes frames, the log and checkpoints. Particle arrays are readable as
    `sim.particles.position` etc. (rows are re-sorted into cell order every step; use `id` to
    follow a particle)."""

    def __init__(self, scene: Scene, *, cache_dir=None, progress: bool = False,
                 _state: dict | None = None):
        self.scene = scene
        self.lattice = lattice_for(scene)
        self.box = np.array(self.lattice.size, np.float64)
        self.r_air = self.lattice.r_air
        self.T_a = scene.air.temperature
        self.T_max = max([e.temperature for e in scene.explosion] + [2.0 * self.T_a])
        self.wkind = WEIGHTS[scene.model.weight]
        self.open_face = np.array(open_faces(scene), np.bool_)  # the open-face support's
        self.wall_face = ~self.open_face  # the wall support's (taken in `integrate`)
        self.rules = build_rules(scene, self.lattice)
        self.impedance = self._face_impedance()
        self.sources = [FlameSource(e) for e in scene.explosion]
        self.pair = PairResult(0)
        self.settle = SettleSummary()
        if _state is None:
            self.rng = np.random.default_rng(scene.scene.seed)
            self.particles = self._initial_particles(cache_dir, progress)
            self.n_air_init = self.particles.count(AIR)
            self.rho_initial = self._initial_density()
            self.time = 0.0
            self.step_index = 0
            self.frame_index = 0
        else:
            self._restore(_state)

    # ------------------------------------------------------------------ initial state
    def _initial_particles(self, cache_dir, progress) -> Particles:
        air_pos, wall_pos = self.lattice.positions()
        if self.scene.air.settle == "fire":
            from .settle import settle_atmosphere

            result = settle_atmosphere(self.scene, self.lattice, self.rng, cache_dir=cache_dir,
                                       progress=progress)
            air_pos, wall_pos = result.air_position, result.wall_position
            self.settle = SettleSummary("fire", result.iterations, result.removed,
                                        result.max_acceleration, result.seconds, result.cached)
        a = self.scene.air
        air_pos = jittered(air_pos, a.jitter * self.lattice.spacing, self.scene.scene.seed)
        p = Particles(capacity=int(1.2 * (len(air_pos) + len(wall_pos))) + 1024)
        p.add(wall_pos, temperature=a.temperature, mass=a.mass, radius=self.r_air, kind=WALL)
        p.add(air_pos, velocity=np.asarray(a.velocity), temperature=a.temperature, mass=a.mass,
              radius=self.r_air, kind=AIR)
        return p

    def _face_impedance(self) -> FaceImpedance | None:
        """The outside air's answer on the faces of rules that ask for it ("farfield")."""
        rules = [r for r in self.rules if r.impedance > 0]
        if not rules:
            return None
        s = self.scene
        c = max(r.impedance for r in rules) * sound_speed(
            self.lattice.spacing, s.model.c_int, self.r_air, s.air.mass)
        faces = [f for r in rules for f in r.faces]
        return FaceImpedance(faces, self.box, self.lattice.spacing, c, s.air.velocity,
                             s.model.c_buo > 0, s.air.temperature)

    def _initial_density(self) -> float | None:
        """Median number density of the air at t = 0, the smoothed and farfield rules' `rho_0`
        (None when no rule needs it)."""
        needs = any(r.name == "upwind" and r.cfg.variant != "paper" for r in self.rules)
        p = self.particles
        if not needs or p.count(AIR) == 0:
            return None
        self._bin_and_pair_pass()
        return float(np.median(self.pair.density[: p.n][p.kind == AIR]))

    def _bin_and_pair_pass(self) -> None:
        """Stages 3–4: sort into cell order, then the pair pass into `self.pair`."""
        p, m = self.particles, self.scene.model
        grid = bin_particles(p, self.box, SMALL_RADIUS_FACTOR * self.r_air)
        self.pair = pair_pass(p, grid, self.box, self.open_face, self.scene.air.spacing_factor,
                              m.c_int, m.c_vis, m.c_con, self.wkind, out=self.pair)

    # ------------------------------------------------------------------ the step
    def step(self) -> StepRecord:
        """Advance one adaptive step (the recipe in the module docstring)."""
        p, t = self.particles, self.scene.time
        self._emit()
        self._update_radii()
        self._bin_and_pair_pass()
        acc, tdot = self._particle_terms()
        limits = step_limits(p, acc, self.pair.stiffness[: p.n], self.r_air, t)
        dt, dt_limit = limits.binding()
        if self.impedance is not None:
            self.impedance.damp(p, dt)
        add_ignition_heating(p.temperature, p.heat_rate, p.heat_target, tdot, p.n, dt)
        support = integrate(p.position, p.velocity, p.temperature, acc, tdot, p.kind, p.pending,
                            p.n, dt, self.T_a, p.mass, p.radius, self.box, self.wall_face,
                            self.scene.model.c_int)
        complete_inflow(p, self.box)
        events = self._apply_boundaries(dt)
        self.step_index += 1
        self.time += dt
        frames = self._frames_passed()
        counts, v_max, energy = p.census()
        impulse = tuple(float((a + b) * dt) for a, b in zip(self.pair.wall_force, support))
        return StepRecord(self.step_index, self.time, dt, dt_limit, events, frames,
                          counts=counts, v_max=v_max, kinetic_energy=energy, wall_impulse=impulse)

    def _emit(self) -> None:
        for source in self.sources:
            source.emit(self.particles, self.time, self.rng, self.scene.model.k)

    def _update_radii(self) -> None:
        p = self.particles
        update_radii(p.temperature, p.mass, p.radius, p.kind, p.n, self.scene.model.k, self.T_a,
                     self.scene.air.mass)

    def _particle_terms(self):
        """Total acceleration and temperature rate: pair pass plus buoyancy and radiation."""
        p, m = self.particles, self.scene.model
        acc, tdot = self.pair.acc[: p.n], self.pair.tdot[: p.n]
        add_particle_terms(p.temperature, p.kind, p.pending, p.n, acc, tdot, m.c_buo,
                           m.gravity, self.T_a, m.c_rad, self.T_max)
        return acc, tdot

    def _apply_boundaries(self, dt: float) -> StepEvents:
        a, p = self.scene.air, self.particles
        r_max = float(p.radius.max()) if p.n else self.r_air
        reach = max((rule.reach_factor for rule in self.rules), default=2.0) * r_max
        ctx = StepContext(p, self.pair, self.box, self.rng, self.n_air_init, self.r_air,
                          a.mass, a.temperature, self.time, dt, reach=reach,
                          rho_initial=self.rho_initial)
        for rule in self.rules:
            rule.apply(ctx)
        ctx.finish()
        return ctx.events

    # ------------------------------------------------------------------ counts
    def counts(self) -> dict[str, int]:
        """`n_air` (pending excluded), `n_flame`, `n_wall`, `n_pending`."""
        return self.particles.census()[0]

    # ------------------------------------------------------------------ checkpoints
    def checkpoint_state(self) -> tuple[dict, dict]:
        """(particle arrays, metadata) that restore this simulation exactly."""
        meta = {
            "time": self.time,
            "step": self.step_index,
            "frame": self.frame_index,
            "n_air_init": self.n_air_init,
            "rho_initial": self.rho_initial,
            "emitted": [s.emitted for s in self.sources],
            "rng": self.rng.bit_generator.state,
            "settle": self.settle.__dict__,
        }
        return self.particles.state(), meta

    def _restore(self, state: dict) -> None:
        arrays, meta = state["arrays"], state["meta"]
        self.particles = Particles.from_state(arrays)
        self.time = float(meta["time"])
        self.step_index = int(meta["step"])
        self.frame_index = int(meta["frame"])
        self.n_air_init = int(meta["n_air_init"])
        self.rho_initial = meta["rho_initial"]
        for s, k in zip(self.sources, meta["emitted"]):
            s.emitted = int(k)
        self.rng = np.random.default_rng()
        self.rng.bit_generator.state = meta["rng"]
        self.settle = SettleSummary(**meta["settle"])

    @classmethod
    def from_state(cls, scene: Scene, arrays: dict, meta: dict) -> Simulation:
        """The simulation that `checkpoint_state()` returned (arrays, meta) for."""
        return cls(scene, _state={"arrays": arrays, "meta": meta})

    @classmethod
    def from_checkpoint(cls, scene: Scene, path: Path) -> Simulation:
        return cls.from_state(scene, *read_checkpoint(path))

    # ------------------------------------------------------------------ frames
    @property
    def n_frames(self) -> int:
        """Frames after frame 0 (`frame_count`)."""
        return frame_count(self.scene)

    def _frames_passed(self) -> tuple[int, ...]:
        """Advance `frame_index` past every frame time the clock has reached; their indices."""
        fps, passed = self.scene.scene.fps, []
        while (self.frame_index < self.n_frames
               and (self.frame_index + 1) / fps <= self.time + 1e-12):
            self.frame_index += 1
            passed.append(self.frame_index)
        return tuple(passed)

    def frame_particles(self, t: float) -> SimpleNamespace:
        """The particles at frame time `t`, at most one step before the clock, so that steps
        need not land on frames [choice; SPEC §3 clips them]. Positions lie on the step's
        straight path: semi-implicit Euler moves each particle by `u dt` with the step's final
        `u`, wall support included, so `x - u (time - t)` is exact. Other fields are the
        step's end values."""
        p = self.particles
        position = p.position - p.velocity * (self.time - t)
        walls = np.flatnonzero(p.kind == WALL)  # at rest, but keep them exactly where they are
        position[walls] = p.position[walls]
        return SimpleNamespace(position=position, velocity=p.velocity, temperature=p.temperature,
                               radius=p.radius, kind=p.kind, id=p.id, pending=p.pending)
