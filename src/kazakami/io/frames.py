"""Frame files: `frames/frame_NNNNNN.npz` (six digits; frame 0 is the initial state).

Fields: `position` (N,3), `velocity` (N,3), `temperature`, `radius` (float32), `kind` (uint8:
0 air, 1 flame, 2 wall), `id` (int64, never reused), `pending` (bool), scalars `time`, `step`,
`domain_size` (3,) float64, the rounded box, and `flames_only` (bool). Written atomically.

What a full run can afford (`[output]`, `FrameLayout`): flames go into every frame, the air,
wall and pending rows only into every `air_every`-th frame, frame 0 and the last frame; the
frames in between carry `flames_only = True`. Frames are deflate-compressed (level 1: as small
as numpy's level 6 on frames, in a third of the time) unless `compress = false`. Frames written
before `flames_only` existed hold every particle; readers treat a missing flag as False
(`has_air`).

`FrameWriter` compresses and writes frames in a background thread, off the step loop (zlib and
file writes release the GIL), together with the log's rows, in the order they were given: a row
reaches `log.csv` only after every frame handed over before it is on disk.
"""

from __future__ import annotations

import queue
import threading
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..particles import FLAME
from .atomic import atomic_open

FRAME_DIR = "frames"
FLAMES_ONLY = "flames_only"

# Bytes per particle in a frame file, compressed or not: (a frame with every particle, a
# flames-only frame). Measured on the demo and on fig9a at resolution 0.4 (docs/performance.md,
# "Output size"): still air compresses better than flames.
BYTES_PER_PARTICLE = {True: (24.0, 33.0), False: (42.0, 42.0)}
# A checkpoint holds the full float64 state (83 B a particle); the newest two are kept.
CHECKPOINT_BYTES_PER_PARTICLE = 2 * 83.0


@dataclass(frozen=True)
class FrameLayout:
    """Which particles each frame of a run of `n_frames` (+ frame 0) holds, and whether frames
    are compressed: the `[output]` table's `air_every` and `compress`."""

    air_every: int = 1
    compress: bool = False
    n_frames: int | None = None  # the last frame; None: no last frame to keep whole

    @classmethod
    def of(cls, output, n_frames: int) -> FrameLayout:
        return cls(output.air_every, output.compress, n_frames)

    def has_air(self, index: int) -> bool:
        return index % self.air_every == 0 or index == self.n_frames

    def air_frames(self) -> int:
        """How many of the frames 0..n_frames hold the air."""
        n = self.n_frames
        return n // self.air_every + 1 + (n % self.air_every != 0)

    def expected_bytes(self, n_all: int, n_flames: int) -> int:
        """Frames and checkpoints of a run with `n_all` particles of which at most `n_flames`
        are flames (an upper bound when every emitted flame stays in the box)."""
        per_full, per_flame = BYTES_PER_PARTICLE[self.compress]
        full = self.air_frames()
        frames = per_full * full * n_all + per_flame * (self.n_frames + 1 - full) * n_flames
        return int(frames + CHECKPOINT_BYTES_PER_PARTICLE * n_all)


def frame_path(out: Path, index: int) -> Path:
    return Path(out) / FRAME_DIR / f"frame_{index:06d}.npz"


def _savez_fast(f, **arrays) -> None:
    """`np.savez_compressed` at deflate level 1 (`np.load` reads it the same way)."""
    with zipfile.ZipFile(f, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as z:
        for name, value in arrays.items():
            with z.open(f"{name}.npy", "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asanyarray(value), allow_pickle=False)


def frame_arrays(particles, index: int, time: float, step: int, box,
                 layout: FrameLayout = FrameLayout()) -> dict[str, np.ndarray]:
    """The fields of frame `index`, copied out of `particles` (which may change afterwards)."""
    p = particles
    with_air = layout.has_air(index)
    rows = slice(None) if with_air else p.kind == FLAME
    return dict(
        position=p.position[rows].astype(np.float32),
        velocity=p.velocity[rows].astype(np.float32),
        temperature=p.temperature[rows].astype(np.float32),
        radius=p.radius[rows].astype(np.float32),
        kind=p.kind[rows].astype(np.uint8),
        id=p.id[rows].astype(np.int64),
        pending=p.pending[rows].astype(bool),
        time=np.float64(time),
        step=np.int64(step),
        domain_size=np.asarray(box, np.float64),
        flames_only=np.bool_(not with_air),
    )


def save_frame(out: Path, index: int, arrays: dict, compress: bool) -> Path:
    """Write the fields of `frame_arrays` as frame `index` of `out`, atomically."""
    path = frame_path(out, index)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_open(path) as f:
        (_savez_fast if compress else np.savez)(f, **arrays)
    return path


def write_frame(out: Path, index: int, particles, time: float, step: int, box,
                layout: FrameLayout = FrameLayout()) -> Path:
    return save_frame(out, index, frame_arrays(particles, index, time, step, box, layout),
                      layout.compress)


class FrameWriter:
    """Frames and log rows written by one background thread, in the order they were handed
    over: a row reaches the log only after every frame handed over before it is on disk (the
    log is flushed after each frame, as the run loop did). At most `pending` frames wait
    beside the one being written (each a copy of the particles, 42 B a row). An error in the
    thread is raised by the next call; the thread then writes nothing more."""

    def __init__(self, out: Path, layout: FrameLayout, log, pending: int = 0):
        self.out, self.layout, self.log = Path(out), layout, log
        self._slots = threading.Semaphore(pending + 1)
        self._queue: queue.Queue = queue.Queue()
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._work, name="kazakami-frames", daemon=True)
        self._thread.start()

    def _work(self) -> None:
        while True:
            task = self._queue.get()
            try:
                if task is None:
                    return
                kind, value = task
                if self._error is not None:
                    continue
                if kind == "row":
                    self.log.write(value)
                elif kind == "frame":
                    index, arrays = value
                    save_frame(self.out, index, arrays, self.layout.compress)
                    self.log.flush()
                else:  # "sync": everything before it is written
                    self.log.flush()
            except BaseException as exc:  # handed to the run loop by the next call
                self._error = exc
            finally:
                if task is not None and task[0] == "frame":
                    self._slots.release()
                elif task is not None and task[0] == "sync":
                    value.set()
                self._queue.task_done()

    def _check(self) -> None:
        if self._error is not None:
            raise self._error

    def row(self, row: dict) -> None:
        self._check()
        self._queue.put(("row", row))

    def frame(self, index: int, particles, time: float, step: int, box) -> None:
        """Copy frame `index` out of `particles` now; write it in the background."""
        self._check()
        self._slots.acquire()
        try:
            arrays = frame_arrays(particles, index, time, step, box, self.layout)
        except BaseException:
            self._slots.release()
            raise
        self._queue.put(("frame", (index, arrays)))

    def drain(self) -> None:
        """Wait until every frame and row handed over is written (the log flushed)."""
        done = threading.Event()
        self._queue.put(("sync", done))
        done.wait()
        self._check()

    def close(self) -> None:
        """Write what is still queued, stop the thread; raises the thread's error if any."""
        if self._thread.is_alive():
            self._queue.put(None)
            self._thread.join()
        self._check()


def has_air(frame: Mapping) -> bool:
    """Whether a frame (a dict or an open npz) holds the air, wall and pending rows."""
    return FLAMES_ONLY not in frame or not bool(frame[FLAMES_ONLY])


def read_frame(path: Path) -> dict[str, np.ndarray]:
    """All fields of one frame file as arrays (scalars as 0-d arrays)."""
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


def list_frames(out: Path) -> list[Path]:
    """Complete frame files of a run, in order."""
    return sorted((Path(out) / FRAME_DIR).glob("frame_[0-9][0-9][0-9][0-9][0-9][0-9].npz"))
