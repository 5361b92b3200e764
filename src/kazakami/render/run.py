"""Rendering a whole run folder: PNG per frame plus the movie."""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
from pydantic import ValidationError

from ..executor import Task, run_frames
from ..io.atomic import atomic_open
from ..io.run_reader import load_frame, one_line, read_run, resolve_frames
from ..progress import progress_bar
from ..scene.render_settings import RenderSettings
from .errors import RenderError
from .frame import render_frame
from .movie import write_movie


def override(settings: RenderSettings, **updates) -> RenderSettings:
    """Copy of ``settings`` with the non-None ``updates`` applied and
    validated.  Keys may be dotted for sub-models (``"camera.fov"``)."""
    data = settings.model_dump()
    for key, value in updates.items():
        if value is None:
            continue
        node = data
        *parents, leaf = key.split(".")
        for p in parents:
            node = node[p]
        node[leaf] = value
    try:
        return RenderSettings.model_validate(data)
    except ValidationError as exc:
        raise RenderError(f"bad render settings: {one_line(exc)}") from None


def _write_png(path: Path, img) -> None:
    with atomic_open(path) as f:  # a Ctrl-C leaves no half-written PNG, nor a temporary
        iio.imwrite(f, img, extension=".png")


def render_png(src: Path, png: Path, settings: RenderSettings) -> Path:
    """Render frame file ``src`` into ``png`` (written atomically)."""
    frame = load_frame(src)
    _write_png(png, render_frame(frame, settings, frame["domain_size"]))
    return png


def render_run(
    out_dir,
    settings: RenderSettings | None = None,
    frames=None,
    width: int | None = None,
    height: int | None = None,
    movie: bool = True,
    progress: bool = True,
    skip_existing: bool = False,
    executor=None,
) -> list[Path]:
    """Render the frames of run folder ``out_dir``.

    ``settings`` default to the ``[render]`` table of ``out_dir/scene.toml``;
    ``width`` / ``height`` override them.  ``frames``: None (all present),
    a spec string (see :mod:`kazakami.io.frame_selection`) or frame numbers.
    Writes ``out_dir/render/frame_NNNNNN.png`` for each frame and, if
    ``movie``, ``out_dir/movie.mp4`` from those frames in order.
    ``skip_existing`` keeps PNGs newer than their frame file (handy while a
    run is still going).  ``executor`` (:mod:`kazakami.executor`, e.g. a Dask
    cluster) renders the frames as tasks after the first, which is rendered
    here to fill numba's cache.  Returns the PNG paths in frame order.
    """
    out_dir = Path(out_dir)
    info = read_run(out_dir)
    settings = override(settings or info.settings, width=width, height=height)
    fps = settings.fps or info.fps
    chosen = resolve_frames(out_dir, frames)
    rdir = out_dir / "render"
    rdir.mkdir(exist_ok=True)

    written: list[Path] = []
    todo: list[tuple[Path, Path]] = []
    for number, src in chosen.items():
        png = rdir / f"frame_{number:06d}.png"
        written.append(png)
        if skip_existing and png.is_file() and png.stat().st_mtime >= src.stat().st_mtime:
            shape = iio.improps(png).shape
            if shape[:2] == (settings.height, settings.width):
                continue
        todo.append((src, png))

    if executor is None or not executor.spawns_processes or len(todo) < 2:
        for src, png in progress_bar(todo, desc=f"render {info.name}", unit="frame",
                                     disable=not progress):
            render_png(src, png, settings)
    else:
        _render_on(executor, todo, settings, rdir, progress)

    if movie and written:
        write_movie(written, out_dir / "movie.mp4", fps=fps, quality=settings.movie_quality)
    return written


def _render_on(executor, todo, settings, rdir: Path, progress: bool) -> None:
    render_png(*todo[0], settings)  # here first: the kernels compiled into numba's cache
    tasks = [Task(png.stem, render_png, (src.absolute(), png.absolute(), settings))
             for src, png in todo[1:]]
    failed = run_frames(executor, tasks, rdir, "render", progress)
    if failed:
        raise RenderError(f"{len(failed)} of {len(todo)} frames failed: " + "; ".join(failed))
