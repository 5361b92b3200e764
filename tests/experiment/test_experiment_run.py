"""`kazakami experiment`: every run of a figure, reused, resumed, compared, end to end."""

import json

import numpy as np
import pytest

from kazakami.cli import main
from kazakami.experiment import plan_for
from kazakami.io.checkpoint import list_checkpoints
from kazakami.io.frames import list_frames, read_frame
from kazakami.lattice import lattice_for
from kazakami.scene import load_scene

COARSE = ["--resolution", "0.1", "--duration", "0.5", "-q"]


@pytest.fixture(scope="module")
def fig9(tmp_path_factory):
    out = tmp_path_factory.mktemp("exp") / "fig9"
    status = main(["experiment", "fig9", "-o", str(out), "--no-sheets", *COARSE])
    return out, status


def test_plans_hold_the_papers_runs_and_kazakamis_defaults():
    plan = plan_for("fig9")
    assert len(plan.runs) == 16 and plan.reference == "fig9d-inflow"
    assert plan.runs[:4] == ["fig9a-inflow", "fig9a-periodic", "fig9a-upwind", "fig9a"]
    assert plan_for("fig8").runs == ["fig8-inflow", "fig8-periodic", "fig8-upwind", "fig8"]


def test_fig9_end_to_end(fig9):
    out, status = fig9
    assert status == 0
    plan = plan_for("fig9")
    for name in plan.runs:
        summary = json.loads((out / "runs" / name / "summary.json").read_text())
        assert not summary["interrupted"] and summary["frames"] == 15
        scene = load_scene(name, overrides=["scene.duration=0.5"], resolution=0.1)
        first = read_frame(list_frames(out / "runs" / name)[0])
        assert np.count_nonzero(first["kind"] == 2) == lattice_for(scene).counts()[1]
    report = (out / "report" / "report.md").read_text()
    assert "## Against the paper" in report and "Reference run: **fig9d-inflow**" in report
    assert "fewer particles than (d) (paper: 37.6%)" in report
    metrics = json.loads((out / "report" / "metrics.json").read_text())
    assert [r["label"] for r in metrics["runs"]] == plan.runs
    assert metrics["reference"] == "fig9d-inflow"
    assert (out / "report" / "by_domain.png").stat().st_size > 0


def test_second_call_reuses_and_a_stopped_run_is_resumed(fig9):
    out, _ = fig9
    runs = out / "runs"
    stamps = {p: p.stat().st_mtime_ns for p in runs.glob("*/frames/*.npz")}
    # as if one run had been killed after frame 12: no summary, no later frames or checkpoints
    victim = runs / "fig9b-periodic"
    last = read_frame(list_frames(victim)[-1])
    (victim / "summary.json").unlink()
    for frame in list_frames(victim)[13:]:
        frame.unlink()
    for checkpoint in list_checkpoints(victim):
        if int(checkpoint.stem.split("_")[1]) > 12:
            checkpoint.unlink()
    assert main(["experiment", "fig9", "-o", str(out), "--no-sheets", *COARSE]) == 0
    again = read_frame(list_frames(victim)[-1])
    np.testing.assert_array_equal(again["position"], last["position"])
    untouched = {p: t for p, t in stamps.items() if p.parent.parent != victim}
    assert untouched and all(p.stat().st_mtime_ns == t for p, t in untouched.items())
    # resumed from its checkpoint at frame 10, not run again: its early frames were kept
    early = list_frames(victim)[:10]
    assert all(p.stat().st_mtime_ns == stamps[p] for p in early)


def test_other_inputs_in_the_same_folder_are_refused(fig9, capsys):
    out, _ = fig9
    assert main(["experiment", "fig9", "-o", str(out), "--resolution", "0.2", "-q"]) == 2
    assert "other inputs: resolution 0.1 (now 0.2)" in capsys.readouterr().err


def test_bad_input(tmp_path, capsys):
    assert main(["experiment", "fig7", "-o", str(tmp_path / "x")]) == 2
    assert "no experiment named 'fig7'" in capsys.readouterr().err
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("mine")
    assert main(["experiment", "fig8", "-o", str(tmp_path / "busy"), *COARSE]) == 2
    assert "holds no experiment.json" in capsys.readouterr().err
    assert main(["experiment", "fig8", "-o", str(tmp_path / "y"), "--set", "air.mas=1",
                 *COARSE]) == 2
    assert not (tmp_path / "y").exists()


def test_fig8_in_parallel_jobs_with_sheets(tmp_path):
    out = tmp_path / "fig8"
    assert main(["experiment", "fig8", "-o", str(out), "--jobs", "2", "--resolution", "0.1",
                 "--duration", "0.2", "-q"]) == 0
    assert (out / "report" / "sheet.png").stat().st_size > 0
    for name in plan_for("fig8").runs:
        assert json.loads((out / "runs" / name / "summary.json").read_text())["frames"] == 6


def test_a_report_that_cannot_be_made_is_a_failure_not_a_traceback(fig9, monkeypatch, capsys):
    from kazakami.analysis.errors import AnalysisError
    from kazakami.experiment import report

    def broken(*args, **kwargs):
        raise AnalysisError("run 'fig9a-inflow': frames have different fps")

    monkeypatch.setattr(report, "write_experiment_report", broken)
    out, _ = fig9
    assert main(["experiment", "fig9", "-o", str(out), "--no-sheets", *COARSE]) == 1
    assert "experiment report: run 'fig9a-inflow'" in capsys.readouterr().err


WARM_CHECK = """
import importlib, json, pkgutil, sys
import kazakami
from numba.core.registry import CPUDispatcher
from kazakami.experiment.execute import warm_numba_cache
from kazakami.scene import load_scene
from kazakami.simulation import Simulation

def compiled():
    found = {}
    for info in pkgutil.walk_packages(kazakami.__path__, "kazakami."):
        if info.name.startswith(("kazakami.export.blender", "kazakami.blender.kazakami_run",
                                 "kazakami.blender.cycles_frames")):
            continue  # scripts and the add-on for Blender's own Python (they import bpy)
        for name, f in vars(importlib.import_module(info.name)).items():
            if isinstance(f, CPUDispatcher) and f.__module__ == info.name:
                found[f"{info.name}.{name}"] = len(f.signatures)
    return found

scene = load_scene("demo", overrides=sys.argv[1:])
before = compiled()
warm_numba_cache([scene], progress=False)
warmed = compiled()
sim = Simulation(scene)
while sim.frame_index < sim.n_frames:
    sim.step()
print(json.dumps([before, warmed, compiled()]))
"""


def test_the_warm_up_compiles_what_a_run_compiles():
    """In a fresh process: after `warm_numba_cache`, a whole run of the scene compiles
    nothing more (so workers started after it only load numba's cache)."""
    import subprocess
    import sys

    overrides = ["air.settle=none", "domain.size=[4.0, 3.0, 4.0]", "scene.duration=0.6",
                 "explosion[0].position=[2.0, 1.0, 2.0]", "explosion[0].count=300"]
    done = subprocess.run([sys.executable, "-c", WARM_CHECK, *overrides], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    before, warmed, after = json.loads(done.stdout)
    assert not any(before.values())
    assert sum(n > 0 for n in warmed.values()) >= 10
    assert after == warmed
