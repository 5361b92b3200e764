"""Running a simulation into an output folder: frames, log rows and checkpoints, a progress bar,
a clean stop on Ctrl-C or SIGTERM, a loud stop on a blow-up, and resuming a stopped run bit for
bit after checking that it is the same run.

The runner owns the run; `kazakami.simulation` knows nothing of folders. `run(sim, out)` runs a
simulation that exists; `run_scene(scene, out)` builds it (and settles its atmosphere) with the
folder already claimed, so that a second run into the same folder is refused at once and a
`--force` replacement is undone by a Ctrl-C during the settle; `resume_simulation(out)`
continues a stopped run.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import tomli_w

from .faces import FACE_NAMES
from .interrupts import graceful_stop
from .io.atomic import atomic_open
from .io.checkpoint import (
    CHECKPOINT_DIR,
    list_checkpoints,
    read_newest_checkpoint,
    scene_digest,
    write_checkpoint,
    write_state,
)
from .io.frames import FrameLayout, FrameWriter, frame_path, write_frame
from .io.output_folder import OutputFolderError, claim, holds_run
from .io.steplog import StepLog
from .progress import progress_bar
from .scene.loader import load_scene
from .simulation import SettleSummary, Simulation
from .stability import StabilityCheck, Unstable

__all__ = ["OutputFolderError", "RunSummary", "holds_run", "resume_simulation", "run",
           "run_scene"]


@dataclass
class RunSummary:
    steps: int = 0
    frames: int = 0
    wall_time: float = 0.0
    interrupted: bool = False
    stopped_by: str | None = None  # "SIGINT" or "SIGTERM" when interrupted
    unstable: str | None = None  # the blow-up's message
    settle: SettleSummary = field(default_factory=SettleSummary)


def scene_text(scene) -> str:
    """The resolved scene as `scene.toml` holds it."""
    return tomli_w.dumps(scene.to_toml_dict())


def _warn(msg: str) -> None:
    print(f"kazakami: warning: {msg}", file=sys.stderr)


def _log_row(sim, rec, wall_time: float) -> dict:
    row = {"step": rec.step, "time": rec.time, "dt": rec.dt, "dt_limit": rec.dt_limit,
           "wall_time": round(wall_time, 4), **rec.counts,
           "wall_corrections": rec.events.wall_corrections,
           **{f"wall_impulse_{a}": rec.wall_impulse[k] for k, a in enumerate("xyz")},
           "v_max": rec.v_max,
           "kinetic_energy": rec.kinetic_energy}
    for i, f in enumerate(FACE_NAMES):
        row[f"outflow_{f}"] = int(rec.events.outflow[i])
        row[f"inflow_{f}"] = int(rec.events.inflow[i])
    return row


def _state(sim, wall_time: float, digest: str) -> tuple[dict, dict]:
    arrays, meta = sim.checkpoint_state()
    meta["wall_time"] = wall_time
    meta["scene_sha256"] = digest
    meta["scene"] = sim.scene.to_toml_dict()  # to name what an edit changed
    return arrays, meta


def _changed_keys(a, b, prefix: str = "") -> list[str]:
    """Dotted keys whose values differ between two scene dicts."""
    if not (isinstance(a, dict) and isinstance(b, dict)):
        return [] if a == b else [prefix or "the scene"]
    keys = sorted(set(a) | set(b), key=str)
    return [k for key in keys
            for k in _changed_keys(a.get(key), b.get(key), f"{prefix}.{key}" if prefix else key)]


def run(sim: Simulation, out, *, progress: bool = True, force: bool = False) -> RunSummary:
    """Run `sim` to its scene's duration, writing into folder `out` (see `kazakami.io`).
    Refuses a folder that holds another run unless `force` (which replaces it only once the
    new run has written its first frame), or that another run is using."""
    with claim(Path(out), force=force) as folder:
        return _loop(sim, Path(out), progress=progress, on_started=folder.commit)


def run_scene(scene, out, *, force: bool = False, progress: bool = True, on_settled=None):
    """Claim `out`, build the simulation of `scene` (settling its atmosphere) and run it;
    `on_settled(sim)` is called before the first step. Returns (sim, summary)."""
    with claim(Path(out), force=force) as folder:
        sim = Simulation(scene, progress=progress)
        if on_settled is not None:
            on_settled(sim)
        return sim, _loop(sim, Path(out), progress=progress, on_started=folder.commit)


def resume_simulation(out, progress: bool = True, check=None):
    """Continue the run in `out` from its newest readable checkpoint, after checking that
    `scene.toml` is the scene it was written with and that its earlier frames are there;
    `check(scene)` may refuse it too (the size guards). Returns (sim, summary)."""
    out = Path(out)
    with claim(out, resume=True):
        if not (out / "scene.toml").exists() or not list_checkpoints(out):
            raise OutputFolderError(
                f"{out}: holds no run to resume (no scene.toml or checkpoint)")
        scene = load_scene(out / "scene.toml")
        if check is not None:
            check(scene)
        path, arrays, meta = read_newest_checkpoint(out, warn=_warn)
        _check_resumable(out, scene, path, meta)
        sim = Simulation.from_state(scene, arrays, meta)
        # frames written after the checkpoint are rewritten identically by the resumed run
        wall_time = float(meta.get("wall_time", 0.0))
        return sim, _loop(sim, out, progress=progress, resume_wall_time=wall_time)


def _check_resumable(out: Path, scene, checkpoint: Path, meta: dict) -> None:
    written = meta.get("scene_sha256")
    if written is None:
        _warn(f"{checkpoint} carries no scene hash (an older kazakami wrote it): "
              f"{out / 'scene.toml'} cannot be checked against it")
    elif written != scene_digest(scene_text(scene)):
        changed = _changed_keys(meta.get("scene", {}), scene.to_toml_dict())
        raise OutputFolderError(
            f"{out / 'scene.toml'}: differs from the scene that {checkpoint.name} was written "
            f"with ({', '.join(changed[:5])}); a resume continues the same run only: undo the "
            "edit, or start the edited scene as a new run (another -o folder, or --force)")
    frame = int(meta["frame"])
    missing = [frame_path(out, i).name for i in range(frame + 1)
               if not frame_path(out, i).exists()]
    if missing:
        shown = ", ".join(missing[:3]) + (f" and {len(missing) - 3} more" if len(missing) > 3
                                          else "")
        raise OutputFolderError(
            f"{out}: frames before the checkpoint {checkpoint.name} are missing ({shown}); the "
            "run cannot be resumed whole: start it again with --force")
    if not (out / "log.csv").exists():
        raise OutputFolderError(f"{out / 'log.csv'}: missing, so the resumed run would lack the "
                                "log of its first steps: start it again with --force")


def _loop(sim, out: Path, *, progress: bool, on_started=None,
          resume_wall_time: float | None = None) -> RunSummary:
    resume = resume_wall_time is not None
    layout = FrameLayout.of(sim.scene.output, sim.n_frames)
    digest = scene_digest(scene_text(sim.scene))
    if not resume:
        with atomic_open(out / "scene.toml") as f:
            f.write(scene_text(sim.scene).encode())
        write_frame(out, 0, sim.particles, sim.time, sim.step_index, sim.box, layout)
        write_checkpoint(out, sim.frame_index, *_state(sim, 0.0, digest))
        if on_started is not None:
            on_started()
    wall_offset = resume_wall_time or 0.0
    log = StepLog(out / "log.csv", resume_after_step=sim.step_index if resume else None)
    summary = RunSummary(settle=sim.settle)
    stability = StabilityCheck(sim)
    start = time.perf_counter() - wall_offset
    every = sim.scene.output.checkpoint_every
    bar = progress_bar(total=sim.n_frames, initial=sim.frame_index, unit="frame",
                       disable=not progress, dynamic_ncols=True, desc=sim.scene.scene.name)
    steps_at_start = sim.step_index
    writer = FrameWriter(out, layout, log)  # frames and log rows, off the step loop
    try:
        with graceful_stop() as stop:
            while sim.frame_index < sim.n_frames:
                rec = sim.step()
                wall = time.perf_counter() - start
                reason = stability.check(rec, sim.particles)
                if reason is None:
                    for k in rec.frames:  # before the row: a row on disk implies its frames
                        t = k / sim.scene.scene.fps
                        writer.frame(k, sim.frame_particles(t), t, sim.step_index, sim.box)
                writer.row(_log_row(sim, rec, wall))
                if reason is not None:
                    writer.drain()
                    path = out / CHECKPOINT_DIR / f"unstable_step_{rec.step:06d}.npz"
                    write_state(path, *_state(sim, wall, digest))
                    summary.unstable = (f"{StabilityCheck.message(rec, reason)}; its state is "
                                        f"in {path}, every frame before it is intact")
                    break
                if rec.frames:
                    if any(k % every == 0 or k == sim.n_frames for k in rec.frames):
                        writer.drain()  # a checkpoint only once the frames before it are
                        write_checkpoint(out, sim.frame_index, *_state(sim, wall, digest))
                    c = rec.counts
                    rate = (sim.step_index - steps_at_start) / max(wall - wall_offset, 1e-9)
                    bar.set_postfix_str(
                        f"t={sim.time:.2f}s steps/s={rate:.1f} air={c['n_air']} "
                        f"flame={c['n_flame']} pending={c['n_pending']}", refresh=False)
                    bar.update(len(rec.frames))
                if stop and sim.frame_index < sim.n_frames:
                    writer.drain()
                    write_checkpoint(out, sim.frame_index, *_state(sim, wall, digest))
                    summary.interrupted = True
                    summary.stopped_by = stop.name
                    break
    finally:
        bar.close()
        try:
            writer.close()
        finally:
            log.close()
    summary.steps = sim.step_index
    summary.frames = sim.frame_index
    summary.wall_time = time.perf_counter() - start
    with atomic_open(out / "summary.json", "w") as f:
        json.dump({**asdict(summary), "n_air_init": sim.n_air_init, **sim.counts(),
                   "domain_size": list(map(float, sim.box))}, f, indent=2)
    if summary.unstable:
        raise Unstable(summary.unstable)
    return summary
