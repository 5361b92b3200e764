"""What the studies share (a module, not a study): the benchmarks' harness on the import path
(what was measured on which machine and code, a run's step-log figures), and their runs made,
reused and resumed by `kazakami.experiment`'s plans (`run_plan`), as `kazakami experiment` does.

Every study in `studies/` runs as `python studies/NAME.py` and imports `from study_plan import
harness` (the script's folder is first on `sys.path`).
"""

from __future__ import annotations

import json
import sys
import tomllib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
import harness
import harness.cases  # the scaling series' sizes, for reference_compare

from kazakami.analysis.runs import read_log
from kazakami.experiment.execute import run_plan

SIDES = ("x-", "x+", "y+", "z-", "z+")  # the open faces of the paper's scenes


def reference_step():
    """`tests/reference_step.py`: the test suite's slow SciPy + numpy step of the same model."""
    sys.path.insert(0, str(ROOT / "tests"))
    import reference_step

    return reference_step


def run_scenes(out: Path, study: str, inputs: dict, scenes: dict) -> dict[str, Path]:
    """Run (or reuse, or resume) each scene of `scenes` ({name: Scene}) in `out/runs/NAME`;
    `inputs` are recorded in `out/STUDY.json` and a later call with other inputs is refused.
    Returns {name: run folder}."""
    result = run_plan(Path(out), f"{study}.json", {"study": study, **inputs}, scenes)
    print(result.summary(), flush=True)
    return dict(zip(scenes, result.folders))


def log_stats(run: Path) -> dict:
    """A finished run's figures from its step log: steps, v_max, wall time and corrections,
    inflow and outflow per face, and the floor's push beyond its push at rest."""
    fig = harness.log_figures(run)
    air0 = json.loads((run / "summary.json").read_text())["n_air_init"]
    stats = {
        "steps": fig["steps"], "v_max": fig["v_max"]["max"], "v_med": fig["v_max"]["median"],
        "wall_time": fig["wall_time"], "wall_corrections": fig["wall_corrections"],
        "inflow": sum(fig["inflow"].values()), "outflow": fig["outflow"], "air0": int(air0),
        "particle_steps": fig["particle_steps"],
    }
    if "wall_impulse" in fig:  # logs of 40a2d73: the wall-safety rule's momentum
        stats["wall_impulse"] = fig["wall_impulse"]
    log = read_log(run / "log.csv")
    if "wall_impulse_y" in log and len(log["dt"]):
        # the floor's push beyond what it carries at rest (the first step's rate: the
        # atmosphere's weight on the floor, the open top's support), over the whole run
        rest_rate = log["wall_impulse_y"][0] / log["dt"][0]
        stats["wall_impulse"] = float(np.sum(log["wall_impulse_y"]) - rest_rate * np.sum(log["dt"]))
    with open(run / "scene.toml", "rb") as fh:
        stats["air_mass"] = float(tomllib.load(fh)["air"]["mass"])
    return stats
