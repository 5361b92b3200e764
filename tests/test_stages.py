"""The step's stages are data, and boundary rules act in them only through their hooks: a rule
that `simulation.py` has never heard of takes part in every stage it asks for."""

import numpy as np
import pytest

from kazakami.boundaries import BoundaryRule
from kazakami.boundaries.upwind_inflow import UpwindInflow
from kazakami.scene import validate_scene
from kazakami.simulation import Simulation

OPEN = ("x-", "x+", "y+", "z-", "z+")
UPWIND = {"type": "outflow", "inflow": "upwind"}


def _scene(variant="farfield"):
    """A small box in a wind, wall floor, upwind inflow on the other faces."""
    return validate_scene({
        "domain": {"size": [3.0, 3.0, 3.0]},
        "air": {"settle": "none", "jitter": 0.0, "velocity": [1.0, 0.0, 0.0]},
        "boundary": {"y-": "wall", **dict.fromkeys(OPEN, UPWIND), "upwind": {"variant": variant}},
    })


class Probe(BoundaryRule):
    """A rule unknown to the simulation that records which of its hooks ran, and when."""

    name = "probe"
    order = 9

    def __init__(self, calls):
        super().__init__([0], None, None)
        self.calls = calls

    def before_integrate(self, particles, dt):
        self.calls.append(("before_integrate", dt))

    def apply(self, ctx):
        self.calls.append(("apply", ctx.dt))

    def state(self):
        return {"probe_steps": sum(1 for c in self.calls if c[0] == "apply")}

    def restore(self, meta):
        self.calls.append(("restore", meta["probe_steps"]))


def test_step_runs_the_stages_in_order_through_the_clock():
    sim = Simulation(_scene())
    seen = []
    sim.clock = lambda name, run: (seen.append(name), run())
    record = sim.step()
    assert seen == [name for name, _ in Simulation.STAGES]
    assert record.dt > 0 and record.events is not None


def test_a_rule_takes_part_through_its_hooks_alone():
    sim = Simulation(_scene())
    calls = []
    sim.rules.append(Probe(calls))
    record = sim.step()
    assert calls == [("before_integrate", record.dt), ("apply", record.dt)]
    arrays, meta = sim.checkpoint_state()
    assert meta["probe_steps"] == 1
    resumed = Simulation.from_state(sim.scene, arrays, meta)  # the scene's rules only
    resumed.rules.append(probe := Probe([]))
    probe.restore(meta)
    assert probe.calls == [("restore", 1)]


def test_the_upwind_rule_keeps_its_rho_0_under_the_old_checkpoint_key():
    sim = Simulation(_scene())
    (rule,) = [r for r in sim.rules if isinstance(r, UpwindInflow)]
    # measured at t = 0 from the pair pass: the unsettled lattice has the lattice's density
    assert rule.rho_initial == pytest.approx(rule.rho_0, rel=1e-9)
    sim.step()
    arrays, meta = sim.checkpoint_state()
    assert meta["rho_initial"] == rule.rho_initial  # what checkpoints before the hooks held
    resumed = Simulation.from_state(sim.scene, arrays, meta)
    (again,) = [r for r in resumed.rules if isinstance(r, UpwindInflow)]
    assert again.rho_initial == rule.rho_initial
    assert np.array_equal(resumed.step().events.inflow, sim.step().events.inflow)


def test_the_paper_variant_measures_no_rho_0():
    sim = Simulation(_scene("paper"))
    (rule,) = [r for r in sim.rules if isinstance(r, UpwindInflow)]
    assert rule.rho_initial is None and rule.impedance is None
