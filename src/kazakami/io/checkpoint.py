"""Checkpoints: the full float64 state, the random state and counters, to resume a run
bit for bit (`kazakami run --resume OUT`)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .atomic import atomic_open

CHECKPOINT_DIR = "checkpoints"
KEEP = 2


def checkpoint_path(out: Path, frame: int) -> Path:
    return Path(out) / CHECKPOINT_DIR / f"checkpoint_{frame:06d}.npz"


def write_checkpoint(out: Path, frame: int, particle_state: dict, meta: dict) -> Path:
    """Write a checkpoint atomically and keep only the newest few."""
    path = checkpoint_path(out, frame)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_open(path) as f:
        np.savez(f, **particle_state, meta=np.array(json.dumps(meta)))
    for old in list_checkpoints(out)[:-KEEP]:
        old.unlink(missing_ok=True)
    return path


def list_checkpoints(out: Path) -> list[Path]:
    return sorted((Path(out) / CHECKPOINT_DIR).glob("checkpoint_[0-9]*[0-9].npz"))


def read_checkpoint(path: Path) -> tuple[dict, dict]:
    with np.load(path) as z:
        state = {k: z[k] for k in z.files if k != "meta"}
        meta = json.loads(str(z["meta"]))
    return state, meta
