"""Blow-up detection: a run whose numbers leave the range of any working run stops loudly.

The run loop (`kazakami.runner`) calls `StabilityCheck.check` after every step; the physics
kernels know nothing of it. It trips when

- the step collapses: the adaptive limit (speed, acceleration, stiffness: any but `dt_max`,
  which the user chooses) stays below `DT_FLOOR` of the frame interval, that is more than
  10,000 steps per frame, for `COLLAPSE_STEPS` steps in a row;
- speeds pass `SPEED_FACTOR` times the larger of the lattice sound speed
  `c_s = s sqrt(c_int / (2 r_air m_air))` (SPEC §6; 11.5 with the paper's parameters) and the
  fastest speed the scene sets (explosions, wind, fixed inflow);
- a temperature passes `TEMPERATURE_FACTOR` times the hottest source: conduction and radiation
  only even temperatures out, so a hotter particle is a numerical failure;
- a non-finite value appears (dt, v_max, kinetic energy, temperature);
- the atmosphere empties: fewer than `AIR_LEFT` of the air at t = 0 is left.

The margins against measured runs are in docs/model.md ("When a run blows up").
"""

from __future__ import annotations

import math

import numpy as np

DT_FLOOR = 1e-4  # of the frame interval; measured runs: dt >= 0.04 frame intervals
COLLAPSE_STEPS = 20  # a single tiny step (two particles emitted on top of each other) is fine
SPEED_FACTOR = 50.0  # measured explosions: v_max <= 9 c_s
TEMPERATURE_FACTOR = 10.0
AIR_LEFT = 0.01
CHOSEN_LIMITS = ("dt_max",)  # limits a user sets: a small step there is no collapse


class Unstable(RuntimeError):
    """The run blew up; the message says at which step, how, and where its state was saved."""


def sound_speed(spacing: float, c_int: float, r_air: float, m_air: float) -> float:
    """The lattice sound speed `s sqrt(c_int / (2 r_air m_air))` (SPEC §6)."""
    return spacing * math.sqrt(c_int / (2.0 * r_air * m_air))


class StabilityCheck:
    """The thresholds of one simulation (see the module docstring)."""

    def __init__(self, sim):
        scene = sim.scene
        self.c_sound = sound_speed(sim.lattice.spacing, scene.model.c_int, sim.r_air,
                                   scene.air.mass)
        set_speeds = [float(np.linalg.norm(e.velocity)) for e in scene.explosion]
        set_speeds += [float(np.linalg.norm(scene.air.velocity)), scene.boundary.inflow.speed]
        self.v_bound = SPEED_FACTOR * max(self.c_sound, *set_speeds)
        self.dt_floor = DT_FLOOR / scene.scene.fps
        self.t_bound = TEMPERATURE_FACTOR * sim.T_max
        self.air_floor = AIR_LEFT * sim.n_air_init
        self._collapsed = 0

    def check(self, rec, particles) -> str | None:
        """Why the state after step `rec` is a blow-up, or None when it is not."""
        t_max = float(particles.temperature.max()) if particles.n else 0.0
        values = {"dt": rec.dt, "v_max": rec.v_max, "kinetic energy": rec.kinetic_energy,
                  "temperature": t_max}
        bad = [k for k, v in values.items() if not math.isfinite(v)]
        if bad:
            return f"non-finite {', '.join(bad)}"
        if not rec.v_max <= self.v_bound:
            return (f"speed above {self.v_bound:.3g} ({SPEED_FACTOR:g} x the larger of the sound "
                    f"speed {self.c_sound:.3g} and the scene's fastest speed)")
        if not t_max <= self.t_bound:
            return (f"temperature {t_max:.3g} K above {self.t_bound:.3g} "
                    f"({TEMPERATURE_FACTOR:g} x the hottest source)")
        air = rec.counts.get("n_air", 0) + rec.counts.get("n_pending", 0)
        if self.air_floor > 0 and air < self.air_floor:
            return (f"the atmosphere has emptied: {air} air left of "
                    f"{round(self.air_floor / AIR_LEFT)} at t = 0 (below {AIR_LEFT:.0%})")
        collapsed = rec.dt_limit not in CHOSEN_LIMITS and rec.dt < self.dt_floor
        self._collapsed = self._collapsed + 1 if collapsed else 0
        if self._collapsed >= COLLAPSE_STEPS:
            return (f"the step has collapsed: the {rec.dt_limit} limit below {self.dt_floor:.3g} "
                    f"({DT_FLOOR:g} of a frame) for {COLLAPSE_STEPS} steps")
        return None

    @staticmethod
    def message(rec, reason: str) -> str:
        return (f"unstable at step {rec.step}, t = {rec.time:.6g}: v_max {rec.v_max:.3g}, "
                f"dt {rec.dt:.3g}: {reason}")
