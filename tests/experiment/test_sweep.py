"""`kazakami sweep`: the grid, its run folders, bad --vary input, reuse as the grid grows,
the report's table and failed runs (here, one run after the other; on a cluster:
tests/test_executor.py)."""

import csv
import json

import pytest

from kazakami.cli import main
from kazakami.experiment.sweep import SweepError, parse_vary, plan_sweep, split_values

# c_near, the key varied below, changes a run only where inflow happens; in this tiny box the
# default rule injects 1 particle in 0.6 s (326 leave), so the smoothed rule is used
TINY = ["--set", "air.settle=none", "--set", "boundary.upwind.variant=smoothed",
        "--set", "domain.size=[4.0, 3.0, 4.0]",
        "--set", "explosion[0].position=[2.0, 1.0, 2.0]", "--set", "explosion[0].count=300",
        "--duration", "0.6", "--no-sheets", "-q"]


def test_values_split_on_commas_outside_brackets_and_quotes():
    assert split_values("1, 2.5,3") == ["1", "2.5", "3"]
    assert split_values("[5,0,0],[10, 0, 0]") == ["[5,0,0]", "[10, 0, 0]"]
    assert split_values('"a,b",paper') == ['"a,b"', "paper"]
    with pytest.raises(ValueError, match="unclosed bracket"):
        split_values("[1,2")
    with pytest.raises(ValueError, match="unmatched"):
        split_values("1],2")


def test_the_grid_names_its_runs_by_value_and_seed():
    sweep = plan_sweep("demo", ["boundary.upwind.c_near=2,3",
                                "explosion[0].velocity=[0,1,0],[0, 2, 0]"],
                       seeds=2, overrides=["scene.seed=7"])
    assert sweep.seeds == (7, 8) and sweep.name == "demo"
    names = list(sweep.scenes())
    assert names[:3] == ["c_near=2,velocity=0_1_0,seed=7", "c_near=2,velocity=0_1_0,seed=8",
                         "c_near=2,velocity=0_2_0,seed=7"]
    assert len(names) == 8
    scene = sweep.scenes()["c_near=3,velocity=0_2_0,seed=8"]
    assert scene.boundary.upwind.c_near == 3.0 and list(scene.explosion[0].velocity) == [0, 2, 0]
    assert scene.scene.seed == 8
    clash = plan_sweep("demo", ["boundary.upwind.exclusion=0.9", "boundary.inflow.speed=1,2",
                                "air.spacing_factor=0.8"])
    assert clash.short_keys() == ["exclusion", "speed", "spacing_factor"]
    assert plan_sweep("demo", [], seeds=3).run_name((), 2) == "seed=2"


@pytest.mark.parametrize("vary, message", [
    (["c_near"], "--vary 'c_near': expected KEY=V1,V2,..."),
    (["boundary.upwind.c_near=2,,3"], "--vary 'boundary.upwind.c_near=2,,3': an empty value"),
    (["boundary.upwind.c_near="], "an empty value"),
    (["boundary.upwind.c_near=2,2"], "--vary boundary.upwind.c_near: value 2 given twice"),
    (["explosion[0].velocity=[1,0,0"], "unclosed bracket"),
    (["scene.seed=1,2"], "--vary scene.seed: give --seeds N instead"),
    (["boundary.upwind.c_near=2", "boundary.upwind.c_near=3"], "the key is varied twice"),
    (["explosion[0].count=1", "explosion.0.count=2"], "the key is varied twice"),
    (["boundary.upwind.c_nar=2,3"],
     "--vary boundary.upwind.c_nar=2: boundary.upwind.c_nar: unknown key; valid keys: variant"),
    (["boundary.upwind.c_near=2,fast"], "--vary boundary.upwind.c_near=fast: "
                                        "boundary.upwind.c_near: expected a number, "
                                        "got str 'fast'"),
    (["explosion[3].count=1"], "--vary explosion[3].count=1: --set explosion[3].count: no entry"),
])
def test_bad_vary_is_one_line_and_writes_nothing(tmp_path, capsys, vary, message):
    out = tmp_path / "sweep"
    args = [a for v in vary for a in ("--vary", v)]
    assert main(["sweep", "demo", *args, "-o", str(out), *TINY]) == 2
    err = capsys.readouterr().err
    assert err.startswith("kazakami: error: --vary") and message in err
    assert err.count("\n") == 1
    assert not out.exists()


def test_bad_seeds_and_a_bad_reference(tmp_path, capsys):
    out = tmp_path / "sweep"
    assert main(["sweep", "demo", "--seeds", "0", "-o", str(out), *TINY]) == 2
    assert capsys.readouterr().err == ("kazakami: error: --seeds: expected a whole number "
                                       ">= 1, got 0\n")
    assert main(["sweep", "demo", "--reference", str(tmp_path / "nope"), "-o", str(out),
                 *TINY]) == 2
    assert "nope" in capsys.readouterr().err
    assert not out.exists()
    with pytest.raises(SweepError):
        parse_vary("=1")


@pytest.fixture(scope="module")
def grown(tmp_path_factory):
    """A sweep of one value, then the same sweep with a second value and the first run as
    the reference of the discrepancy."""
    out = tmp_path_factory.mktemp("sweep") / "sweep"
    first = main(["sweep", "demo", "--vary", "boundary.upwind.c_near=2", "-o", str(out), *TINY])
    stamps = {p: p.stat().st_mtime_ns for p in out.glob("runs/*/frames/*.npz")}
    second = main(["sweep", "demo", "--vary", "boundary.upwind.c_near=2,3", "-o", str(out),
                   "--reference", str(out / "runs" / "c_near=2,seed=1"), *TINY])
    return out, first, second, stamps


def test_a_grown_grid_reuses_the_runs_it_has(grown, capsys):
    out, first, second, stamps = grown
    assert first == second == 0
    assert len(stamps) == 19 and all(p.stat().st_mtime_ns == t for p, t in stamps.items())
    assert sorted(p.name for p in (out / "runs").iterdir()) == ["c_near=2,seed=1",
                                                                "c_near=3,seed=1"]
    manifest = json.loads((out / "sweep.json").read_text())
    assert manifest["grid"] == {"boundary.upwind.c_near": ["2", "3"]}


def test_the_report_has_one_row_per_combination_with_the_discrepancy(grown):
    out = grown[0]
    with open(out / "report" / "sweep.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["boundary.upwind.c_near"] for r in rows] == ["2", "3"]
    assert float(rows[0]["discrepancy_mean"]) == 0.0  # the reference against itself
    assert float(rows[1]["discrepancy_mean"]) > 0.0
    assert rows[0]["discrepancy_sd"] == "nan"  # one seed: no spread
    metrics = json.loads((out / "report" / "metrics.json").read_text())
    assert metrics["reference"] == "c_near=2,seed=1" and len(metrics["runs"]) == 2
    report = (out / "report" / "report.md").read_text()
    assert "Discrepancy from c_near=2,seed=1." in report
    assert "| boundary.upwind.c_near | seeds | backflow |" in report


def test_other_shared_inputs_are_refused(grown, capsys):
    out = grown[0]
    assert main(["sweep", "demo", "--vary", "boundary.upwind.c_near=2", "-o", str(out), *TINY,
                 "--set", "model.c_int=20"]) == 2
    err = capsys.readouterr().err
    assert "holds a sweep with other inputs: overrides" in err and err.count("\n") == 1


def test_a_failed_run_fails_the_sweep_and_the_others_finish(tmp_path, monkeypatch, capsys):
    from kazakami.experiment import execute

    run_scene = execute.run_scene

    def fails_for_seed_2(scene, out, **kwargs):
        if scene.scene.seed == 2:
            raise FloatingPointError("the step blew up")
        return run_scene(scene, out, **kwargs)

    monkeypatch.setattr(execute, "run_scene", fails_for_seed_2)  # where run_one looks it up
    out = tmp_path / "sweep"
    assert main(["sweep", "demo", "--seeds", "2", "-o", str(out), *TINY]) == 1
    assert capsys.readouterr().err == ("kazakami: error: 1 of 2 runs failed: seed=2: "
                                       "FloatingPointError: the step blew up\n")
    assert json.loads((out / "runs" / "seed=1" / "summary.json").read_text())["frames"] == 18
    assert not (out / "report").exists()
