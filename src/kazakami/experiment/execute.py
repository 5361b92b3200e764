"""Running an experiment's plan into one folder, reusing what is already there.

Layout of the experiment folder `OUT`::

    OUT/experiment.json        what was asked (experiment, resolution, overrides): a later call
                               with other inputs is refused instead of mixing two experiments
    OUT/runs/NAME/             one run folder per scene of the plan (`kazakami run` layout)
    OUT/report/                the comparison (`kazakami compare`) and the paper's figures

A run whose folder holds a finished run of the same resolved scene is reused; a stopped one
(Ctrl-C, a kill) is resumed from its newest checkpoint; anything else is run afresh. So running
the same command again continues a stopped experiment.
"""

from __future__ import annotations

import json
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import tomli_w

from ..io.atomic import atomic_open
from ..io.checkpoint import list_checkpoints
from ..lattice import lattice_for
from ..progress import progress_bar
from ..scene import load_scene
from ..simulation import frame_count
from .plans import Experiment

MANIFEST = "experiment.json"


class ExperimentError(ValueError):
    """An experiment that cannot be run as asked (bad folder, other inputs in it)."""


class ExperimentInterrupted(RuntimeError):
    """Ctrl-C: the runs under way wrote checkpoints; the same command continues them."""


def run_state(out: Path, scene) -> str:
    """`"finished"`, `"stopped"` (resumable), `"changed"` (another scene) or `"new"`."""
    scene_file = out / "scene.toml"
    if not scene_file.exists():
        return "new"
    if scene_file.read_text() != tomli_w.dumps(scene.to_toml_dict()):
        return "changed"
    summary = out / "summary.json"
    if summary.exists():
        done = json.loads(summary.read_text())
        if not done.get("interrupted") and done.get("frames", 0) >= frame_count(scene):
            return "finished"
    return "stopped" if list_checkpoints(out) else "new"


def run_one(name: str, out: str, resolution: float, overrides: list[str], progress: bool,
            threads: int | None = None) -> dict:
    """Bring the run of scene `name` in folder `out` to its end (see the module docstring)."""
    from ..runner import prepare_output, resume_simulation
    from ..simulation import Simulation

    if threads:
        import numba

        numba.set_num_threads(threads)
    out = Path(out)
    scene = load_scene(name, overrides=overrides, resolution=resolution)
    state = run_state(out, scene)
    if state == "finished":
        return {"name": name, "state": "reused", "interrupted": False}
    if state == "stopped":
        _, summary = resume_simulation(out, progress=progress)
    else:
        prepare_output(out, force=True)
        summary = Simulation(scene, progress=progress).run(out, progress=progress)
    return {"name": name, "state": state, "interrupted": summary.interrupted}


def _check_folder(out: Path, manifest: dict) -> None:
    path = out / MANIFEST
    if path.exists():
        earlier = json.loads(path.read_text())
        if earlier != manifest:
            diff = ", ".join(f"{k} {earlier.get(k)!r} (now {v!r})" for k, v in manifest.items()
                             if earlier.get(k) != v)
            raise ExperimentError(f"{out} holds an experiment with other inputs: {diff}; "
                                  "choose another -o folder")
    elif out.exists() and any(out.iterdir()):
        raise ExperimentError(f"{out} is not empty and holds no {MANIFEST}: choose an empty or "
                              "new -o folder")


def run_experiment(plan: Experiment, out: Path, *, resolution: float = 1.0, jobs: int = 1,
                   overrides: list[str] | None = None, progress: bool = True) -> list[Path]:
    """Run (or reuse) every run of `plan` under `out/runs` and return their folders in plan
    order. Scenes are validated before anything is written (a `SceneError` leaves no trace)."""
    overrides = list(overrides or [])
    out = Path(out)
    scenes = {name: load_scene(name, overrides=overrides, resolution=resolution)
              for name in plan.runs}
    manifest = {"experiment": plan.name, "resolution": float(resolution), "overrides": overrides}
    _check_folder(out, manifest)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    with atomic_open(out / MANIFEST, "w") as f:
        json.dump(manifest, f, indent=2)
    folders = {name: out / "runs" / name for name in plan.runs}
    todo = [n for n in plan.runs if run_state(folders[n], scenes[n]) != "finished"]
    if jobs <= 1:
        for name in todo:
            done = run_one(name, str(folders[name]), resolution, overrides, progress)
            if done["interrupted"]:
                raise ExperimentInterrupted(name)
    elif todo:
        _run_parallel(todo, folders, scenes, resolution, overrides, jobs, progress)
    return [folders[n] for n in plan.runs]


def _run_parallel(todo, folders, scenes, resolution, overrides, jobs, progress) -> None:
    """Largest runs first (the longest jobs start early), `cores // jobs` numba threads each."""
    size = {n: sum(lattice_for(scenes[n]).counts()) for n in todo}
    todo = sorted(todo, key=lambda n: -size[n])
    threads = max(1, (os.cpu_count() or 1) // jobs)
    bar = progress_bar(total=len(todo), unit="run", desc="experiment", disable=not progress)
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"))
    try:
        futures = {pool.submit(run_one, n, str(folders[n]), resolution, overrides, False,
                               threads): n for n in todo}
        interrupted = []
        for fut in as_completed(futures):
            done = fut.result()
            if done["interrupted"]:
                interrupted.append(done["name"])
            bar.set_postfix_str(f"{done['name']} {done['state']}", refresh=False)
            bar.update(1)
        if interrupted:
            raise ExperimentInterrupted(", ".join(interrupted))
    except KeyboardInterrupt:
        raise ExperimentInterrupted("parallel runs") from None
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
        bar.close()
