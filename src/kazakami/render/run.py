"""Rendering a whole run folder: PNG per frame plus the movie."""

from __future__ import annotations

import os
from pathlib import Path

import imageio.v3 as iio
from pydantic import ValidationError

from ..progress import progress_bar
from .frame import render_frame
from .frames import RenderError, list_frames, load_frame, read_run
from .movie import write_movie
from .selection import parse_frames, select_frames
from .settings import RenderSettings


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
        raise RenderError(f"bad render settings:\n{exc}") from None


def resolve_frames(run_dir, frames) -> dict[int, Path]:
    """Existing frames of a run picked by ``frames`` (None = all, a spec
    string like ``"0:100:2"``, or an iterable of frame numbers)."""
    available = list_frames(run_dir)
    if not available:
        raise RenderError(f"no frame files (frame_NNNNNN.npz) in {Path(run_dir) / 'frames'}")
    if frames is None:
        return available
    items = parse_frames(frames) if isinstance(frames, str) else [int(f) for f in frames]
    chosen = select_frames(items, available)
    if not chosen:
        raise RenderError(
            f"--frames {frames!r} matches none of the frames in {Path(run_dir) / 'frames'}"
        )
    return {n: available[n] for n in chosen}


def _write_png(path: Path, img) -> None:
    tmp = path.with_name(path.stem + ".tmp.png")
    iio.imwrite(tmp, img)
    os.replace(tmp, path)


def render_run(
    out_dir,
    settings: RenderSettings | None = None,
    frames=None,
    width: int | None = None,
    height: int | None = None,
    movie: bool = True,
    progress: bool = True,
    skip_existing: bool = False,
) -> list[Path]:
    """Render the frames of run folder ``out_dir``.

    ``settings`` default to the ``[render]`` table of ``out_dir/scene.toml``;
    ``width`` / ``height`` override them.  ``frames``: None (all present),
    a spec string (see :mod:`kazakami.render.selection`) or frame numbers.
    Writes ``out_dir/render/frame_NNNNNN.png`` for each frame and, if
    ``movie``, ``out_dir/movie.mp4`` from those frames in order.
    ``skip_existing`` keeps PNGs newer than their frame file (handy while a
    run is still going).  Returns the PNG paths in frame order.
    """
    out_dir = Path(out_dir)
    info = read_run(out_dir)
    settings = override(settings or info.settings, width=width, height=height)
    fps = settings.fps or info.fps
    chosen = resolve_frames(out_dir, frames)
    rdir = out_dir / "render"
    rdir.mkdir(exist_ok=True)

    written: list[Path] = []
    bar = progress_bar(chosen.items(), total=len(chosen), desc=f"render {info.name}",
                       unit="frame", disable=not progress)
    for number, src in bar:
        png = rdir / f"frame_{number:06d}.png"
        if skip_existing and png.is_file() and png.stat().st_mtime >= src.stat().st_mtime:
            shape = iio.improps(png).shape
            if shape[:2] == (settings.height, settings.width):
                written.append(png)
                continue
        frame = load_frame(src)
        img = render_frame(frame, settings, frame["domain_size"])
        _write_png(png, img)
        written.append(png)
    bar.close()

    if movie and written:
        write_movie(written, out_dir / "movie.mp4", fps=fps, quality=settings.movie_quality)
    return written
