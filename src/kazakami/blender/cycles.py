"""`kazakami render RUN --engine cycles`: the run's frames rendered by Blender's Cycles.

The VDB frames it needs are exported first (`RUN/export`, reused when newer than the frame);
Blender imports the run with the add-on (`kazakami_run`, the same code as File > Import) and a
camera posed by kazakami's own framing, so that the pictures line up with the built-in
renderer's; then `RUN/render/frame_NNNNNN.png` and `RUN/movie.mp4` as `kazakami render` writes
them. Locally one Blender process renders every frame; on an executor (`--dask`,
`--scheduler`) each frame is a task that starts its own Blender.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import tempfile
from collections import deque
from dataclasses import dataclass
from pathlib import Path

from ..io.run_reader import load_frame, read_run
from ..progress import progress_bar
from ..render.camera import make_camera
from ..render.movie import write_movie
from ..render.run import override, resolve_frames
from ..scene.render_settings import RenderSettings
from .addon import write_addon
from .kazakami_run.run_folder import camera_pose
from .locate import Blender

SCRIPT = Path(__file__).resolve().parent / "cycles_frames.py"  # copied beside the add-on
PROGRESS = "kazakami-cycles-frame"  # the line cycles_frames.py prints after each frame
ADDON_DIR = ".blender-addon"  # in RUN/render: where every worker sees the add-on
DEFAULT_SAMPLES = 32
TAIL = 30  # lines of Blender's output kept for a failure's message


class BlenderFailed(Exception):
    """Blender exited with an error; the message holds its last words (exit status 1)."""


@dataclass(frozen=True)
class CyclesJob:
    """What every Blender process of one render gets (picklable: a Dask task carries it)."""

    blender: Blender
    addon: str  # the folder holding kazakami_run
    run: str
    pose: dict
    width: int
    height: int
    samples: int
    motion_blur: bool

    def config(self, frames: list[tuple[int, str]]) -> dict:
        return {"addon": self.addon, "run": self.run, "pose": self.pose, "width": self.width,
                "height": self.height, "samples": self.samples,
                "motion_blur": self.motion_blur, "frames": frames}


def render_frames(job: CyclesJob, frames: list[tuple[int, str]], on_frame=None) -> list[str]:
    """Render `frames` ([(number, png), ...]) in one Blender process; `on_frame(number)` after
    each. Returns the PNGs. A top-level function: an executor's task."""
    with tempfile.TemporaryDirectory(prefix="kazakami-cycles-") as tmp:
        config = Path(tmp) / "config.json"
        config.write_text(json.dumps(job.config(frames)))
        command = job.blender.command(Path(job.addon) / SCRIPT.name, str(config))
        tail: deque[str] = deque(maxlen=TAIL)
        try:
            process = subprocess.Popen(command, stdout=subprocess.PIPE,
                                       stderr=subprocess.STDOUT, text=True, errors="replace")
        except OSError as exc:
            raise BlenderFailed(f"cannot start {command[0]}: {exc}") from None
        try:
            for line in process.stdout:
                if line.startswith(PROGRESS):
                    if on_frame is not None:
                        on_frame(int(line.split()[1]))
                elif line.strip():
                    tail.append(line.rstrip())
            status = process.wait()
        except BaseException:  # Ctrl-C: Blender got it too; do not leave it rendering
            process.kill()
            process.wait()
            raise
    if status != 0:
        raise BlenderFailed(f"Blender ({job.blender.path}) failed with exit status {status}: "
                            + _last_words(tail))
    return [png for _, png in frames]


def _last_words(tail) -> str:
    """The line of Blender's output that says what went wrong, else its last line."""
    for line in reversed(tail):
        if "Error" in line or "error" in line:
            return line.strip()
    return tail[-1].strip() if tail else "no output"


def export_volumes(run_dir: Path, name: str, frames: dict[int, Path],
                   voxel_size: float | None, progress: bool) -> None:
    """Write `RUN/export/NAME_NNNN.vdb` for the `frames` that lack an up-to-date one (all of
    them when `voxel_size` is given)."""
    from ..export import export_run
    from ..export.source import frame_file

    stale = [n for n, src in frames.items()
             if voxel_size is not None or not _newer(frame_file(run_dir / "export", name, n,
                                                                ".vdb"), src)]
    if stale:
        export_run(run_dir, "vdb", frames=stale, voxel_size=voxel_size, progress=progress)


def _newer(path: Path, than: Path) -> bool:
    return path.is_file() and path.stat().st_mtime >= than.stat().st_mtime


def render_run_cycles(run_dir, blender: Blender, settings: RenderSettings | None = None,
                      frames=None, width: int | None = None, height: int | None = None,
                      samples: int = DEFAULT_SAMPLES, voxel_size: float | None = None,
                      motion_blur: bool = True, movie: bool = True, progress: bool = True,
                      executor=None) -> list[Path]:
    """Render the frames of run folder `run_dir` with Cycles in `blender`; the arguments are
    `render_run`'s (`settings` default to the run's `[render]` table, `width`/`height`
    override them), plus `samples` per pixel and the VDB `voxel_size` (default the run's).
    Returns the PNG paths in frame order."""
    run_dir = Path(run_dir)
    info = read_run(run_dir)
    settings = override(settings or info.settings, width=width, height=height)
    chosen = resolve_frames(run_dir, frames)
    export_volumes(run_dir, info.name, chosen, voxel_size, progress)
    domain_size = load_frame(next(iter(chosen.values())))["domain_size"]
    pose = camera_pose(make_camera(settings.camera, domain_size, settings.width,
                                   settings.height))
    rdir = run_dir / "render"
    rdir.mkdir(exist_ok=True)
    addon_home = rdir / ADDON_DIR
    todo = [(n, str((rdir / f"frame_{n:06d}.png").absolute())) for n in chosen]
    try:
        # the script runs from beside the add-on: its folder comes first on sys.path, and this
        # package's cycles.py would hide Blender's own `cycles` there
        write_addon(addon_home)
        shutil.copyfile(SCRIPT, addon_home / SCRIPT.name)
        job = CyclesJob(blender, str(addon_home.absolute()), str(run_dir.absolute()), pose,
                        settings.width, settings.height, samples, motion_blur)
        if executor is None or not executor.spawns_processes or len(todo) < 2:
            _render_here(job, todo, info.name, progress)
        else:
            _render_on(executor, job, todo, rdir, progress)
    finally:
        shutil.rmtree(addon_home, ignore_errors=True)
    written = [Path(png) for _, png in todo]
    if movie:
        write_movie(written, run_dir / "movie.mp4", fps=settings.fps or info.fps,
                    quality=settings.movie_quality)
    return written


def _render_here(job: CyclesJob, todo, name: str, progress: bool) -> None:
    bar = progress_bar(total=len(todo), desc=f"cycles {name}", unit="frame",
                       disable=not progress)
    try:
        render_frames(job, todo, on_frame=lambda number: bar.update(1))
    finally:
        bar.close()


def _render_on(executor, job: CyclesJob, todo, rdir: Path, progress: bool) -> None:
    from ..executor import Task, run_frames

    tasks = [Task(f"frame_{n:06d}", render_frames, (job, [(n, png)])) for n, png in todo]
    failed = run_frames(executor, tasks, rdir, "cycles", progress)
    if failed:
        raise BlenderFailed(f"{len(failed)} of {len(todo)} frames failed: " + "; ".join(failed))
