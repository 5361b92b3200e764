"""Blow-ups stop loudly: exit 1, a checkpoint of the state, `unstable at step N, t = ...`."""

import json
from types import SimpleNamespace

import pytest
from robustness_helpers import tiny_scene

from kazakami.cli import main
from kazakami.scene import load_scene
from kazakami.simulation import Simulation
from kazakami.stability import SPEED_FACTOR, StabilityCheck


@pytest.mark.parametrize("overrides, reason", [
    (["model.c_int=1e9"], "the step has collapsed"),
    (["explosion[0].mass=1e-9"], "speed above"),
    (["model.c_con=1e6"], "temperature"),
    ([*(f'boundary."{f}"=outflow' for f in ("x-", "x+", "y-", "y+", "z-", "z+")),
      "air.velocity=[20.0, 0.0, 0.0]", "scene.duration=1.0"], "the atmosphere has emptied"),
])
def test_a_blow_up_exits_1_with_a_checkpoint(tmp_path, capsys, overrides, reason):
    out = tmp_path / "run"
    sets = [a for o in overrides for a in ("--set", o)]
    assert main(["run", str(tiny_scene(tmp_path)), "-o", str(out), "-q", *sets]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("kazakami: error: unstable at step ")
    assert ", t = " in err and ": v_max " in err and ", dt " in err and reason in err
    assert list((out / "checkpoints").glob("unstable_step_*.npz"))
    assert json.loads((out / "summary.json").read_text())["unstable"] in err


def _record(v_max, dt=1e-3, limit="speed", n_air=1000):
    return SimpleNamespace(step=1, time=0.1, dt=dt, dt_limit=limit, v_max=v_max,
                           kinetic_energy=1.0, counts={"n_air": n_air, "n_pending": 0})


def test_thresholds_spare_a_violent_run_of_the_papers_parameters():
    sim = Simulation(load_scene("demo", overrides=["air.settle=none",
                                                   "domain.size=[4.0, 3.0, 4.0]",
                                                   "explosion[0].position=[2.0, 1.0, 2.0]"]))
    check = StabilityCheck(sim)
    assert check.c_sound == pytest.approx(11.5, abs=0.05)  # SPEC §6 with the paper's values
    assert check.check(_record(100.0), sim.particles) is None  # today's explosions: 40-100
    assert check.v_bound >= SPEED_FACTOR * check.c_sound
    assert check.check(_record(1.01 * check.v_bound), sim.particles) is not None
    for _ in range(50):  # dt_max and frame clips are the user's and the frames' choice
        assert check.check(_record(1.0, dt=1e-9, limit="dt_max"), sim.particles) is None
    assert check.check(_record(float("nan")), sim.particles).startswith("non-finite")
