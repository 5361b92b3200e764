"""Running a plan of runs into one folder, reusing what is already there.

Layout of the folder `OUT` of an experiment (or of a sweep, with `sweep.json`)::

    OUT/experiment.json        what was asked (experiment, resolution, overrides): a later call
                               with other inputs is refused instead of mixing two experiments
    OUT/runs/NAME/             one run folder per scene of the plan (`kazakami run` layout)
    OUT/report/                the comparison (`kazakami compare`) and the paper's figures

A run whose folder holds a finished run of the same resolved scene is reused; a stopped one
(Ctrl-C, a kill, a Dask worker that died) is resumed from its newest checkpoint; anything else
is run afresh. So running the same command again continues a stopped experiment. The runs go
to an `Executor` (`kazakami.executor`): here, local processes or a Dask cluster.
"""

from __future__ import annotations

import json
import tempfile
from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import tomli_w

from ..executor import Executor, ExecutorError, Interrupted, Task
from ..io.atomic import atomic_open
from ..io.checkpoint import list_checkpoints
from ..lattice import lattice_for
from ..progress import progress_bar
from ..runner import resume_simulation, run_scene
from ..scene import load_scene
from ..scene.resolution import at_resolution
from ..simulation import Simulation, frame_count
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


class RunsFailed(RuntimeError):
    """Some runs raised; the others went on to their end and are reused next time."""


def run_one(name: str, out: str, scene, progress: bool) -> dict:
    """Bring the run of `scene` in folder `out` to its end (see the module docstring). Safe
    to run again after a kill: it resumes from the newest checkpoint."""
    out = Path(out)
    state = run_state(out, scene)
    if state == "finished":
        return {"name": name, "state": "reused"}
    if state == "stopped":
        _, summary = resume_simulation(out, progress=progress)
    else:
        _, summary = run_scene(scene, out, force=True, progress=progress)
    if summary.interrupted:  # Ctrl-C, after a checkpoint: the same command continues it
        raise KeyboardInterrupt(name)
    return {"name": name, "state": state}


#: How the states of `run_state` read once the run is done.
DONE = {"finished": "reused", "new": "new", "stopped": "resumed", "changed": "rerun"}


@dataclass
class PlanResult:
    """The run folders of a plan, in plan order, and what was done to each."""

    folders: list[Path]
    done: dict[str, str]  # name -> "reused", "new", "resumed" or "rerun"
    where: dict[str, str] = field(default_factory=dict)  # name -> Dask worker that ran it

    def summary(self) -> str:
        """One line: `4 runs: 2 new, 2 reused (on workers w0 (1), w1 (1))`."""
        counts = Counter(self.done.values())
        runs = len(self.folders)
        line = f"{runs} run{'s' if runs != 1 else ''}: " + ", ".join(
            f"{counts[d]} {d}" for d in DONE.values() if counts[d])
        if self.where:
            line += " (on workers " + ", ".join(
                f"{w} ({n})" for w, n in sorted(Counter(self.where.values()).items())) + ")"
        return line


def _check_folder(out: Path, manifest_file: str, manifest: dict, fixed=None) -> None:
    """Refuse a folder that holds other files, or a plan whose `fixed` inputs (default: all
    of `manifest`) differ from this one's."""
    path = out / manifest_file
    kind = Path(manifest_file).stem
    if path.exists():
        earlier = json.loads(path.read_text())
        changed = [k for k in (fixed or manifest) if earlier.get(k) != manifest[k]]
        if changed:
            diff = ", ".join(f"{k} {earlier.get(k)!r} (now {manifest[k]!r})" for k in changed)
            article = "an" if kind[0] in "aeiou" else "a"
            raise ExperimentError(f"{out} holds {article} {kind} with other inputs: {diff}; "
                                  "choose another -o folder")
    elif out.exists() and any(out.iterdir()):
        raise ExperimentError(f"{out} is not empty and holds no {manifest_file}: choose an "
                              "empty or new -o folder")


def run_plan(out: Path, manifest_file: str, manifest: dict, scenes: dict, *,
             executor: Executor | None = None, progress: bool = True,
             fixed: Iterable[str] | None = None) -> PlanResult:
    """Run (or reuse) the run of each scene of `scenes` ({name: Scene}) in `out/runs/NAME`,
    on `executor` (default: one after the other here). `manifest` records the inputs in
    `out/manifest_file`; a later call whose `fixed` keys differ is refused."""
    out = Path(out).absolute()  # workers elsewhere need whole paths
    _check_folder(out, manifest_file, manifest, fixed)
    folders = {name: out / "runs" / name for name in scenes}
    states = {name: run_state(folders[name], scene) for name, scene in scenes.items()}
    todo = [name for name in scenes if states[name] != "finished"]
    executor = executor or Executor()
    result = PlanResult(list(folders.values()), {n: DONE[s] for n, s in states.items()})
    if not todo:
        _write_manifest(out, manifest_file, manifest)
        return result
    if executor.spawns_processes:
        warm_numba_cache([scenes[n] for n in todo], progress=progress)
    in_task = progress and not executor.spawns_processes  # one bar per run, here only
    tasks = [Task(n, run_one, (n, str(folders[n]), scenes[n], in_task),
                  weight=sum(lattice_for(scenes[n]).counts())) for n in todo]
    created = not out.exists()
    with executor:
        out.mkdir(parents=True, exist_ok=True)
        try:
            executor.check_shared(out)
        except ExecutorError:
            if created:
                out.rmdir()
            raise
        _write_manifest(out, manifest_file, manifest)
        try:
            outcomes = executor.run(tasks, desc="runs", progress=progress)
        except Interrupted as exc:
            raise ExperimentInterrupted(str(exc)) from None
    failed = [o for o in outcomes if o.error]
    if failed:
        raise RunsFailed(f"{len(failed)} of {len(todo)} runs failed: "
                         + "; ".join(f"{o.label}: {o.error}" for o in failed))
    result.where = {o.label: o.where for o in outcomes if o.where}
    return result


def _write_manifest(out: Path, manifest_file: str, manifest: dict) -> None:
    (out / "runs").mkdir(parents=True, exist_ok=True)
    with atomic_open(out / manifest_file, "w") as f:
        json.dump(manifest, f, indent=2)


def run_experiment(plan: Experiment, out: Path, *, resolution: float = 1.0,
                   executor: Executor | None = None, overrides: list[str] | None = None,
                   progress: bool = True) -> PlanResult:
    """Run (or reuse) every run of `plan` under `out/runs` (folders in plan order). Scenes
    are validated before anything is written (a `SceneError` leaves no trace)."""
    overrides = list(overrides or [])
    scenes = {name: load_scene(name, overrides=overrides, resolution=resolution)
              for name in plan.runs}
    manifest = {"experiment": plan.name, "resolution": float(resolution), "overrides": overrides}
    return run_plan(out, MANIFEST, manifest, scenes, executor=executor, progress=progress)


# ----------------------------------------------------------------------------- numba's cache
WARM_PARTICLES = 3000  # the size of the miniature each warm-up runs
WARM_STEPS = 60  # enough for a miniature to delete and add particles (measured)


def warm_numba_cache(scenes: Iterable, progress: bool = True) -> None:
    """Compile here the kernels runs of `scenes` call, so that worker processes starting at
    once load them from numba's cache instead of compiling them together (numba issue
    #10128: concurrent compiles race on the cache files). `WARM_STEPS` steps of a miniature
    of each kind of scene (face rules, settle) do it; its settle is cached nowhere."""
    kinds = {}
    for scene in scenes:
        key = (scene.air.settle, scene.air.packing, scene.boundary.upwind.variant,
               tuple(sorted((f, r.type, r.inflow) for f, r in scene.boundary.faces.items())))
        kinds.setdefault(key, scene)
    with tempfile.TemporaryDirectory() as settle_cache:
        for scene in progress_bar(kinds.values(), desc="numba cache", unit="scene",
                                  disable=not progress):
            particles = sum(lattice_for(scene).counts())
            small = at_resolution(scene, min(1.0, (WARM_PARTICLES / particles) ** (1 / 3)))
            sim = Simulation(small, cache_dir=settle_cache)
            for _ in range(WARM_STEPS):
                if sim.frame_index >= sim.n_frames:
                    break
                sim.step()
