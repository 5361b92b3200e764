"""Reading a run folder (written by ``kazakami run``) into what the metrics need.

Layout::

    OUT/scene.toml                 the resolved scene: fps, air temperature, explosions
    OUT/frames/frame_NNNNNN.npz    frame 0 is the initial state
    OUT/log.csv                    one row per step (step, time, wall_time, counts, ...)
    OUT/summary.json               written when the run loop ends; absent while it runs

Frames are read one at a time and only the fields asked for: ``np.load`` on an ``.npz``
decompresses a member only when it is accessed, which matters for ~1M-particle runs.
"""

from __future__ import annotations

import csv
import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..io.frames import list_frames
from ..scene.schema import Air
from .errors import AnalysisError

DEFAULT_AIR_TEMPERATURE = Air().temperature


@dataclass
class Explosion:
    """What the direction of an explosion, and aligning runs on it, need from an
    ``[[explosion]]`` table."""

    count: int
    velocity: tuple[float, float, float]
    position: tuple[float, float, float] | None = None  # centre; None when the table lacks it


@dataclass
class Run:
    """One run folder, read up to (not including) its particle data."""

    path: Path
    label: str
    name: str  # [scene] name
    fps: float
    air_temperature: float  # T_a
    explosions: list[Explosion]
    domain_size: np.ndarray  # the rounded box [0, L] per axis, from the first frame
    frames: list[tuple[int, Path]]  # (frame number, file), in order
    summary: dict | None  # summary.json, None while the run has not ended
    log: dict[str, np.ndarray] = field(default_factory=dict)  # log.csv column -> values

    @property
    def finished(self) -> bool:
        return self.summary is not None and not self.summary.get("interrupted", False)

    @property
    def steps(self) -> int | None:
        """Steps taken: from summary.json, else the last log row."""
        if self.summary is not None and "steps" in self.summary:
            return int(self.summary["steps"])
        steps = self.log.get("step")
        return int(steps[-1]) if steps is not None and len(steps) else None

    @property
    def wall_time(self) -> float | None:
        """Seconds the run took: from summary.json, else the last log row."""
        if self.summary is not None and "wall_time" in self.summary:
            return float(self.summary["wall_time"])
        wall = self.log.get("wall_time")
        return float(wall[-1]) if wall is not None and len(wall) else None


def frame_number(path: Path) -> int:
    """``frame_000042.npz`` -> 42."""
    return int(Path(path).stem.removeprefix("frame_"))


def read_fields(path: Path, names, optional=()) -> dict[str, np.ndarray]:
    """The fields ``names`` of one frame file, and those of ``optional`` that it has (only
    those are decompressed)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            missing = [n for n in names if n not in z.files]
            if missing:
                raise AnalysisError(f"frame file {path} lacks {', '.join(missing)}")
            return {n: z[n] for n in [*names, *(o for o in optional if o in z.files)]}
    except AnalysisError:
        raise
    except Exception as exc:  # truncated file, not an npz, ...
        raise AnalysisError(f"cannot read frame file {path}: {exc}") from exc


def read_log(path: Path) -> dict[str, np.ndarray]:
    """``log.csv`` as column -> float array; empty when the file is missing."""
    if not path.is_file():
        return {}
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return {}
    header, body = rows[0], [r for r in rows[1:] if len(r) == len(rows[0])]
    columns = {}
    for i, name in enumerate(header):
        try:
            columns[name] = np.array([float(r[i]) for r in body])
        except ValueError:  # a text column (dt_limit): not needed here
            continue
    return columns


def _read_scene(run_dir: Path) -> dict:
    scene_file = run_dir / "scene.toml"
    if not scene_file.is_file():
        raise AnalysisError(f"no scene.toml in {run_dir}: not a run folder written by "
                            "'kazakami run'")
    try:
        return tomllib.loads(scene_file.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise AnalysisError(f"cannot parse {scene_file}: {exc}") from exc


def _vec3(value) -> tuple[float, float, float]:
    """Three floats, or ValueError / TypeError."""
    out = tuple(float(v) for v in value)
    if len(out) != 3:
        raise ValueError
    return out


def _explosions(doc: dict, run_dir: Path) -> list[Explosion]:
    out = []
    for i, table in enumerate(doc.get("explosion", [])):
        try:
            velocity = _vec3(table.get("velocity", (0.0, 0.0, 0.0)))
            position = _vec3(table["position"]) if "position" in table else None
            out.append(Explosion(int(table.get("count", 0)), velocity, position))
        except (TypeError, ValueError):
            raise AnalysisError(f"bad [[explosion]] {i} in {run_dir / 'scene.toml'}") from None
    return out


def _read_summary(run_dir: Path) -> dict | None:
    path = run_dir / "summary.json"
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise AnalysisError(f"cannot parse {path}: {exc}") from exc


def read_run(path, label: str | None = None, allow_unfinished: bool = False) -> Run:
    """Read a run folder's scene, frame list, log and summary.

    Raises
    ------
    AnalysisError
        The folder is missing, is no run, has no frames, or is unfinished (no summary.json or
        ``interrupted``) and ``allow_unfinished`` is false.
    """
    run_dir = Path(path)
    if not run_dir.is_dir():
        raise AnalysisError(f"run folder not found: {run_dir}")
    doc = _read_scene(run_dir)
    scene = doc.get("scene", {})
    try:
        fps = float(scene.get("fps", 0))
        air_temperature = float(doc.get("air", {}).get("temperature", DEFAULT_AIR_TEMPERATURE))
    except (TypeError, ValueError):
        raise AnalysisError(
            f"bad [scene] fps or [air] temperature in {run_dir / 'scene.toml'}"
        ) from None
    if not fps > 0:
        raise AnalysisError(f"no positive [scene] fps in {run_dir / 'scene.toml'}")
    frames = [(frame_number(p), p) for p in list_frames(run_dir)]
    if not frames:
        raise AnalysisError(
            f"no frames in {run_dir} (expected {run_dir / 'frames'}/frame_NNNNNN.npz)"
        )
    summary = _read_summary(run_dir)
    unfinished = summary is None or summary.get("interrupted", False)
    if unfinished and not allow_unfinished:
        why = "has no summary.json" if summary is None else "was interrupted"
        raise AnalysisError(f"run {run_dir} is unfinished ({why}); finish it with "
                            f"'kazakami run --resume {run_dir}' or pass --allow-unfinished")
    domain_size = np.asarray(read_fields(frames[0][1], ["domain_size"])["domain_size"], np.float64)
    if domain_size.shape != (3,) or not np.all(domain_size > 0):
        raise AnalysisError(f"bad domain_size {domain_size} in {frames[0][1]}")
    return Run(
        path=run_dir,
        label=label or run_dir.resolve().name,
        name=str(scene.get("name") or run_dir.resolve().name),
        fps=fps,
        air_temperature=air_temperature,
        explosions=_explosions(doc, run_dir),
        domain_size=domain_size,
        frames=frames,
        summary=summary,
        log=read_log(run_dir / "log.csv"),
    )
