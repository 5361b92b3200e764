"""The run loop: frames, log rows and checkpoints into an output folder, a progress bar, a
clean stop on Ctrl-C, and resuming a stopped run bit for bit."""

from __future__ import annotations

import json
import shutil
import signal
import time
from dataclasses import asdict
from pathlib import Path

import tomli_w

from .io.atomic import atomic_open
from .io.checkpoint import list_checkpoints, read_checkpoint, write_checkpoint
from .io.frames import FRAME_DIR, FrameLayout, write_frame
from .io.steplog import StepLog
from .progress import progress_bar
from .scene.schema import FACE_NAMES

RUN_MARKERS = ("log.csv", FRAME_DIR, "checkpoints")


class OutputFolderError(ValueError):
    """The output folder cannot be used as asked (it holds another run, or no run to resume)."""


def holds_run(out: Path) -> bool:
    return any((out / m).exists() for m in RUN_MARKERS)


def prepare_output(out: Path, force: bool = False) -> None:
    """Make `out` ready for a new run; refuse to mix with an existing run unless `force`."""
    if out.exists() and not out.is_dir():
        raise OutputFolderError(f"{out} exists and is not a folder")
    if holds_run(out):
        if not force:
            raise OutputFolderError(
                f"{out} already holds a run; use --resume to continue it, --force to replace "
                "it, or choose another -o folder")
        for m in (*RUN_MARKERS, "render", "summary.json", "movie.mp4"):
            target = out / m
            if target.is_dir():
                shutil.rmtree(target)
            else:
                target.unlink(missing_ok=True)
    out.mkdir(parents=True, exist_ok=True)


def write_scene(out: Path, scene) -> None:
    with atomic_open(out / "scene.toml") as f:
        f.write(tomli_w.dumps(scene.to_toml_dict()).encode())


def _log_row(sim, rec, wall_time: float) -> dict:
    row = {"step": rec.step, "time": rec.time, "dt": rec.dt, "dt_limit": rec.dt_limit,
           "wall_time": round(wall_time, 4), **rec.counts,
           "wall_corrections": rec.events.wall_corrections, "v_max": rec.v_max,
           "kinetic_energy": rec.kinetic_energy}
    for i, f in enumerate(FACE_NAMES):
        row[f"outflow_{f}"] = int(rec.events.outflow[i])
        row[f"inflow_{f}"] = int(rec.events.inflow[i])
    return row


def _checkpoint(sim, out: Path, wall_time: float) -> None:
    arrays, meta = sim.checkpoint_state()
    meta["wall_time"] = wall_time
    write_checkpoint(out, sim.frame_index, arrays, meta)


def run_simulation(sim, out: Path, *, progress: bool = True, resume: bool = False):
    from .simulation import RunSummary

    out.mkdir(parents=True, exist_ok=True)
    layout = FrameLayout.of(sim.scene.output, sim.n_frames)
    if not resume:
        write_scene(out, sim.scene)
        write_frame(out, 0, sim.particles, sim.time, sim.step_index, sim.box, layout)
        _checkpoint(sim, out, 0.0)
        wall_offset = 0.0
    else:
        wall_offset = _resume_wall_time(out)
    log = StepLog(out / "log.csv", resume_after_step=sim.step_index if resume else None)
    summary = RunSummary(settle=sim.settle)
    stop = {"requested": False}

    def _on_sigint(signum, frame):
        if stop["requested"]:
            raise KeyboardInterrupt
        stop["requested"] = True

    previous = signal.getsignal(signal.SIGINT)
    try:
        signal.signal(signal.SIGINT, _on_sigint)
    except ValueError:  # not in the main thread
        previous = None
    start = time.perf_counter() - wall_offset
    every = sim.scene.output.checkpoint_every
    bar = progress_bar(total=sim.n_frames, initial=sim.frame_index, unit="frame",
                       disable=not progress, dynamic_ncols=True, desc=sim.scene.scene.name)
    steps_at_start = sim.step_index
    try:
        while sim.frame_index < sim.n_frames:
            rec = sim.step()
            wall = time.perf_counter() - start
            log.write(_log_row(sim, rec, wall))
            if rec.frame_due:
                write_frame(out, sim.frame_index, sim.particles, sim.time, sim.step_index, sim.box,
                            layout)
                log.flush()
                if sim.frame_index % every == 0 or sim.frame_index == sim.n_frames:
                    _checkpoint(sim, out, wall)
                c = rec.counts
                rate = (sim.step_index - steps_at_start) / max(wall - wall_offset, 1e-9)
                bar.set_postfix_str(
                    f"t={sim.time:.2f}s steps/s={rate:.1f} air={c['n_air']} "
                    f"flame={c['n_flame']} pending={c['n_pending']}", refresh=False)
                bar.update(1)
                if stop["requested"]:
                    _checkpoint(sim, out, wall)
                    summary.interrupted = True
                    break
    finally:
        bar.close()
        log.close()
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
    summary.steps = sim.step_index
    summary.frames = sim.frame_index
    summary.wall_time = time.perf_counter() - start
    with atomic_open(out / "summary.json", "w") as f:
        json.dump({**asdict(summary), "n_air_init": sim.n_air_init, **sim.counts(),
                   "domain_size": list(map(float, sim.box))}, f, indent=2)
    return summary


def _resume_wall_time(out: Path) -> float:
    cps = list_checkpoints(out)
    return float(read_checkpoint(cps[-1])[1].get("wall_time", 0.0)) if cps else 0.0


def resume_simulation(out: Path, progress: bool = True):
    """Continue the run in `out` from its newest checkpoint."""
    from .scene.loader import load_scene
    from .simulation import Simulation

    out = Path(out)
    cps = list_checkpoints(out)
    if not (out / "scene.toml").exists() or not cps:
        raise OutputFolderError(f"{out} holds no run to resume (no scene.toml or checkpoint)")
    scene = load_scene(out / "scene.toml")
    sim = Simulation.from_checkpoint(scene, cps[-1])
    # frames written after the checkpoint are rewritten identically by the resumed run
    return sim, sim.run(out, progress=progress, resume=True)
