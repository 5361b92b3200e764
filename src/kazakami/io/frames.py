"""Frame files: `frames/frame_NNNNNN.npz` (six digits; frame 0 is the initial state).

Fields: `position` (N,3), `velocity` (N,3), `temperature`, `radius` (float32), `kind` (uint8:
0 air, 1 flame, 2 wall), `id` (int64, never reused), `pending` (bool), scalars `time`, `step`,
and `domain_size` (3,) float64, the rounded box. Written atomically.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .atomic import atomic_open

FRAME_DIR = "frames"


def frame_path(out: Path, index: int) -> Path:
    return Path(out) / FRAME_DIR / f"frame_{index:06d}.npz"


def write_frame(out: Path, index: int, particles, time: float, step: int, box) -> Path:
    p = particles
    path = frame_path(out, index)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_open(path) as f:
        np.savez(
            f,
            position=p.position.astype(np.float32),
            velocity=p.velocity.astype(np.float32),
            temperature=p.temperature.astype(np.float32),
            radius=p.radius.astype(np.float32),
            kind=p.kind.astype(np.uint8),
            id=p.id.astype(np.int64),
            pending=p.pending.astype(bool),
            time=np.float64(time),
            step=np.int64(step),
            domain_size=np.asarray(box, np.float64),
        )
    return path


def read_frame(path: Path) -> dict[str, np.ndarray]:
    """All fields of one frame file as arrays (scalars as 0-d arrays)."""
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


def list_frames(out: Path) -> list[Path]:
    """Complete frame files of a run, in order."""
    return sorted((Path(out) / FRAME_DIR).glob("frame_[0-9][0-9][0-9][0-9][0-9][0-9].npz"))
