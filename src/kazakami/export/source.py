"""The frame-iteration layer every format shares: a run's frames, picked by `--frames`, read one
at a time into the particles an export writes (flames, and the air on request)."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..io.errors import RunFolderError
from ..io.frames import has_air
from ..io.run_reader import load_frame, read_run, resolve_frames
from ..particles import AIR, FLAME
from ..progress import progress_bar
from ..scene.render_settings import RenderSettings
from .errors import ExportError

FIELDS = ("position", "velocity", "temperature", "radius", "kind", "id")


@dataclass
class Points:
    """The particles of one frame that an export writes: `position`, `velocity` (M, 3) float32,
    `temperature`, `radius` (M,) float32, `kind` (M,) uint8, `id` (M,) int64."""

    number: int  # the frame number, NNNNNN of frame_NNNNNN.npz
    time: float  # simulated seconds
    domain_size: np.ndarray  # (3,) the rounded box [0, L]
    arrays: dict[str, np.ndarray]
    has_air: bool  # False for a flames-only frame ([output] air_every)

    def __len__(self) -> int:
        return len(self.arrays["kind"])

    def __getitem__(self, name: str) -> np.ndarray:
        return self.arrays[name]

    def of_kind(self, kind: int) -> Points:
        keep = self.arrays["kind"] == kind
        return Points(self.number, self.time, self.domain_size,
                      {k: v[keep] for k, v in self.arrays.items()}, self.has_air)


@dataclass
class RunFrames:
    """A run folder's frames chosen for an export."""

    path: Path
    name: str  # [scene] name (file names of the export)
    fps: float
    render: RenderSettings  # the run's [render] table (voxel size, smoothing, T_a)
    frames: dict[int, Path]  # frame number -> file, in order
    air: bool  # write the air (kind 0, not pending) besides the flames

    @property
    def numbers(self) -> list[int]:
        return list(self.frames)

    def read(self, number: int) -> Points:
        """Frame `number`: its flames, and its air when asked for (pending inflow left out)."""
        try:
            frame = load_frame(self.frames[number])
        except RunFolderError as exc:
            raise ExportError(str(exc)) from None
        missing = [k for k in FIELDS if k not in frame]
        if missing:
            raise ExportError(f"frame file {self.frames[number]} lacks {', '.join(missing)}")
        kind = frame["kind"]
        keep = kind == FLAME
        if self.air:
            keep |= (kind == AIR) & ~np.asarray(frame.get("pending", False), bool)
        arrays = {k: np.asarray(frame[k])[keep] for k in FIELDS}
        return Points(number, float(frame["time"]), np.asarray(frame["domain_size"], np.float64),
                      arrays, has_air(frame))

    def __iter__(self) -> Iterator[Points]:
        for number in self.frames:
            yield self.read(number)

    def progress(self, fmt: str, enabled: bool) -> Iterator[Points]:
        """The frames in order, with a progress bar."""
        bar = progress_bar(self, total=len(self.frames), unit="frame", disable=not enabled,
                           desc=f"export {fmt} {self.name}")
        try:
            yield from bar
        finally:
            bar.close()


def frame_file(out_dir: Path, name: str, number: int, suffix: str) -> Path:
    """`out_dir/NAME_0042.suffix`: the frame number at the end of the stem, four digits or more,
    which Blender, Houdini and ParaView read as a sequence."""
    return Path(out_dir) / f"{name}_{number:04d}{suffix}"


def open_run(run, frames=None, air: bool = False) -> RunFrames:
    """The frames of run folder `run` picked by `frames` (None: all; a spec "A:B", "0:300:2",
    "10,20"; or frame numbers), for an export."""
    try:
        info = read_run(run)
        chosen = resolve_frames(run, frames)
    except RunFolderError as exc:
        raise ExportError(str(exc)) from None
    return RunFrames(Path(run), info.name, info.fps, info.settings, chosen, air)
