"""The simulation: initial state and the time step as a recipe of named stages (running it into
an output folder is `kazakami.runner`'s).

One step (DESIGN "One step, as a recipe") runs `Simulation.STAGES` in order:
1. emit             explosion sources add the flames due by now (§6)
2. radii            `r` from `T` (§3, eq. 7–8)
3. bin              sort particles into cell order (both grids of `kazakami.neighbors`)
4. pair_pass        repulsion, viscosity, conduction, density, stiffness, averaged velocity (§3)
5. particle_terms   buoyancy and radiation, no neighbours (eq. 10, 12)
6. dt_limits        the four limits of SPEC §3 (frames fall between steps: `frame_particles`)
7. before_integrate each boundary rule's `before_integrate` hook, once dt is known (a face
                    impedance acts here)
8. integrate        igniting flames heat up; semi-implicit Euler with the wall support taken
                    implicitly on the faces of the rules that carry it
9. complete_inflow  pending inflow particles that are fully inside become fluid (§4.4)
10. boundaries      each rule's `apply`, in the rules' order (§4, §5; `kazakami.boundaries`)
Boundary rules act only through the hooks of `boundaries.base.BoundaryRule` (and their t = 0
`start` and checkpoint `state`): this module names no rule.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from .boundaries import (
    StartContext,
    StepContext,
    StepEvents,
    build_rules,
    complete_inflow,
    open_faces,
    support_faces,
)
from .explosions import FlameSource
from .io.checkpoint import read_checkpoint
from .lattice import lattice_for
from .neighbors import bin_particles
from .particles import AIR, WALL, Particles
from .physics.pair_pass import PairResult, pair_pass
from .physics.particle_pass import add_ignition_heating, add_particle_terms, update_radii
from .physics.terms import WEIGHTS
from .scene.schema import Scene
from .settle import settle_atmosphere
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
class StepWork:
    """What a step's stages hand on to the later ones (besides the particles and `pair`)."""

    acc: np.ndarray | None = None  # (n, 3) total acceleration, from particle_terms
    tdot: np.ndarray | None = None  # (n,) temperature rate, from particle_terms
    dt: float = 0.0  # from dt_limits
    dt_limit: str = ""  # the limit that bound dt
    support: tuple = (0.0, 0.0, 0.0)  # the wall support's push over the step, from integrate
    events: StepEvents | None = None  # from boundaries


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

    # The step's stages in order, (name, method): `step` runs them, a benchmark times them by
    # name through `clock` (module docstring).
    STAGES: tuple[tuple[str, str], ...] = (
        ("emit", "_emit"),
        ("radii", "_update_radii"),
        ("bin", "_bin"),
        ("pair_pass", "_pair_pass"),
        ("particle_terms", "_particle_terms"),
        ("dt_limits", "_dt_limits"),
        ("before_integrate", "_before_integrate"),
        ("integrate", "_integrate"),
        ("complete_inflow", "_complete_inflow"),
        ("boundaries", "_apply_boundaries"),
    )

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
        self.rules = build_rules(scene, self.lattice)
        self.wall_face = support_faces(self.rules)  # the wall support's (taken in `integrate`)
        self.sources = [FlameSource(e) for e in scene.explosion]
        self.grid = None  # the cell grid of the last bin stage
        self.pair = PairResult(0)
        self.work = StepWork()
        self.settle = SettleSummary()
        self.clock = None  # a benchmark's stage timer: `clock(name, run)` calls `run()`
        if _state is None:
            self.rng = np.random.default_rng(scene.scene.seed)
            self.particles = self._initial_particles(cache_dir, progress)
            self.n_air_init = self.particles.count(AIR)
            self._start_rules()
            self.time = 0.0
            self.step_index = 0
            self.frame_index = 0
        else:
            self._restore(_state)

    # ------------------------------------------------------------------ initial state
    def _initial_particles(self, cache_dir, progress) -> Particles:
        air_pos, wall_pos = self.lattice.positions()
        if self.scene.air.settle == "fire":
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

    def _start_rules(self) -> None:
        """t = 0: every rule's `start`, with the pair pass of the initial state when a rule
        needs it (that pass also puts the rows in cell order, as a step would)."""
        pair = None
        if any(rule.needs_initial_pass(self.particles) for rule in self.rules):
            self._bin_and_pair_pass()
            pair = self.pair
        for rule in self.rules:
            rule.start(StartContext(self.particles, pair))

    def _bin_and_pair_pass(self) -> None:
        """The bin and pair_pass stages (also run at t = 0 when a rule needs them)."""
        self._bin()
        self._pair_pass()

    # ------------------------------------------------------------------ the step
    def step(self) -> StepRecord:
        """Advance one adaptive step: the stages of `STAGES` in order (the module docstring)."""
        self.work = work = StepWork()
        for name, method in self.STAGES:
            run = getattr(self, method)
            if self.clock is None:
                run()
            else:
                self.clock(name, run)
        self.step_index += 1
        self.time += work.dt
        frames = self._frames_passed()
        counts, v_max, energy = self.particles.census()
        impulse = tuple(float((a + b) * work.dt)
                        for a, b in zip(self.pair.wall_force, work.support))
        return StepRecord(self.step_index, self.time, work.dt, work.dt_limit, work.events, frames,
                          counts=counts, v_max=v_max, kinetic_energy=energy, wall_impulse=impulse)

    def _emit(self) -> None:
        for source in self.sources:
            source.emit(self.particles, self.time, self.rng, self.scene.model.k)

    def _update_radii(self) -> None:
        p = self.particles
        update_radii(p.temperature, p.mass, p.radius, p.kind, p.n, self.scene.model.k, self.T_a,
                     self.scene.air.mass)

    def _bin(self) -> None:
        self.grid = bin_particles(self.particles, self.box, SMALL_RADIUS_FACTOR * self.r_air)

    def _pair_pass(self) -> None:
        """The pair pass over `self.grid` into `self.pair`."""
        p, m = self.particles, self.scene.model
        self.pair = pair_pass(p, self.grid, self.box, self.open_face,
                              self.scene.air.spacing_factor, m.c_int, m.c_vis, m.c_con,
                              self.wkind, out=self.pair)

    def _particle_terms(self):
        """Total acceleration and temperature rate: pair pass plus buoyancy and radiation."""
        p, m = self.particles, self.scene.model
        acc, tdot = self.pair.acc[: p.n], self.pair.tdot[: p.n]
        add_particle_terms(p.temperature, p.kind, p.pending, p.n, acc, tdot, m.c_buo,
                           m.gravity, self.T_a, m.c_rad, self._radiation_t_max())
        self.work.acc, self.work.tdot = acc, tdot
        return acc, tdot

    def _radiation_t_max(self) -> float:
        """Eq. 12's `T_max` by `[model] t_max`: the hottest source, or the hottest particle now
        (walls and pending inflow sit at `T_a`); kept above `T_a` so that eq. 12 is defined."""
        if self.scene.model.t_max == "source":
            return self.T_max
        p = self.particles
        hottest = float(p.temperature[: p.n].max()) if p.n else self.T_a
        return max(hottest, self.T_a + 1.0)

    def _dt_limits(self) -> None:
        p, work = self.particles, self.work
        limits = step_limits(p, work.acc, self.pair.stiffness[: p.n], self.r_air, self.scene.time)
        work.dt, work.dt_limit = limits.binding()

    def _before_integrate(self) -> None:
        for rule in self.rules:
            rule.before_integrate(self.particles, self.work.dt)

    def _integrate(self) -> None:
        p, work = self.particles, self.work
        add_ignition_heating(p.temperature, p.heat_rate, p.heat_target, work.tdot, p.n, work.dt)
        work.support = integrate(p.position, p.velocity, p.temperature, work.acc, work.tdot,
                                 p.kind, p.pending, p.n, work.dt, self.T_a, p.mass, p.radius,
                                 self.box, self.wall_face, self.scene.model.c_int)

    def _complete_inflow(self) -> None:
        complete_inflow(self.particles, self.box)

    def _apply_boundaries(self) -> None:
        a, p = self.scene.air, self.particles
        r_max = float(p.radius.max()) if p.n else self.r_air
        reach = max((rule.reach_factor for rule in self.rules), default=2.0) * r_max
        ctx = StepContext(p, self.pair, self.box, self.rng, self.n_air_init, self.r_air,
                          a.mass, a.temperature, self.time, self.work.dt, reach=reach)
        for rule in self.rules:
            rule.apply(ctx)
        ctx.finish()
        self.work.events = ctx.events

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
            "emitted": [s.emitted for s in self.sources],
            "rng": self.rng.bit_generator.state,
            "settle": self.settle.__dict__,
        }
        for rule in self.rules:
            meta.update(rule.state())
        return self.particles.state(), meta

    def _restore(self, state: dict) -> None:
        arrays, meta = state["arrays"], state["meta"]
        self.particles = Particles.from_state(arrays)
        self.time = float(meta["time"])
        self.step_index = int(meta["step"])
        self.frame_index = int(meta["frame"])
        self.n_air_init = int(meta["n_air_init"])
        for rule in self.rules:
            rule.restore(meta)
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
