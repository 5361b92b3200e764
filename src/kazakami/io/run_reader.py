"""Reading a run folder: frame files, the scene file and its ``[render]`` table (what the
renderer and the exporters read; writing them is `io.frames` and `runner`).

Layout::

    OUT/scene.toml                  resolved scene ([scene] name, fps; [render])
    OUT/frames/frame_NNNNNN.npz     one per saved frame, written atomically
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydantic import ValidationError

from ..scene.render_settings import RenderSettings
from .errors import RunFolderError
from .frame_selection import parse_frames, select_frames
from .frames import FRAME_DIR
from .frames import list_frames as complete_frames

FRAME_KEYS = ("position", "temperature", "radius", "kind", "domain_size")


@dataclass
class RunInfo:
    path: Path
    name: str
    fps: float
    settings: RenderSettings


def list_frames(run_dir) -> dict[int, Path]:
    """Frame number -> path of every complete frame file in ``run_dir/frames``.

    Temporary files of a frame being written (``*.tmp*``) do not match the
    ``frame_NNNNNN.npz`` pattern and are skipped.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunFolderError(f"run folder not found: {run_dir}")
    fdir = run_dir / FRAME_DIR
    if not fdir.is_dir():
        raise RunFolderError(f"no frames folder in {run_dir} (expected {fdir})")
    return {int(p.stem.removeprefix("frame_")): p for p in complete_frames(run_dir)
            if p.is_file()}


def load_frame(path) -> dict:
    """Load one frame file into a dict of arrays (see the module docstring of
    :mod:`kazakami.render` for the fields)."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except Exception as exc:  # truncated file, not an npz, ...
        raise RunFolderError(f"cannot read frame file {path}: {exc}") from exc
    missing = [k for k in FRAME_KEYS if k not in data]
    if missing:
        raise RunFolderError(f"frame file {path} lacks {', '.join(missing)}")
    return data


def one_line(exc: ValidationError) -> str:
    """A settings validation error as `key: message` items on one line."""
    return "; ".join(f"{'.'.join(map(str, e['loc']))}: {e['msg'].lower()}, got {e['input']!r}"
                     for e in exc.errors())


def read_run(run_dir) -> RunInfo:
    """Read ``scene.toml`` (optional) of a run: name, fps and render settings."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunFolderError(f"run folder not found: {run_dir}")
    scene_file = run_dir / "scene.toml"
    doc = {}
    if scene_file.is_file():
        try:
            doc = tomllib.loads(scene_file.read_text())
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise RunFolderError(f"cannot parse {scene_file}: {exc}") from exc
    scene = doc.get("scene", {}) if isinstance(doc.get("scene", {}), dict) else {}
    try:
        settings = RenderSettings.model_validate(doc.get("render", {}))
    except ValidationError as exc:
        raise RunFolderError(f"bad [render] table in {scene_file}: {one_line(exc)}") from exc
    fps = settings.fps or scene.get("fps") or 30.0
    try:
        fps = float(fps)
        if not 0 < fps < math.inf:
            raise ValueError
    except (TypeError, ValueError):
        raise RunFolderError(f"bad [scene] fps in {scene_file}: {scene.get('fps')!r}") from None
    name = str(scene.get("name") or run_dir.resolve().name)
    return RunInfo(run_dir, name, fps, settings)


def resolve_frames(run_dir, frames) -> dict[int, Path]:
    """Existing frames of a run picked by ``frames`` (None = all, a spec
    string like ``"0:100:2"``, or an iterable of frame numbers)."""
    available = list_frames(run_dir)
    if not available:
        raise RunFolderError(f"no frame files (frame_NNNNNN.npz) in {Path(run_dir) / 'frames'}")
    if frames is None:
        return available
    items = parse_frames(frames) if isinstance(frames, str) else [int(f) for f in frames]
    chosen = select_frames(items, available)
    if not chosen:
        raise RunFolderError(
            f"--frames {frames!r} matches none of the frames in {Path(run_dir) / 'frames'}"
        )
    return {n: available[n] for n in chosen}
