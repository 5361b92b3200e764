"""Checkpoints: the full float64 state, the random state and counters, to resume a run
bit for bit (`kazakami run --resume OUT`)."""

from __future__ import annotations

import hashlib
import json
import re
import zipfile
from pathlib import Path

import numpy as np

from .atomic import atomic_open

CHECKPOINT_DIR = "checkpoints"
KEEP = 2


def checkpoint_path(out: Path, frame: int) -> Path:
    return Path(out) / CHECKPOINT_DIR / f"checkpoint_{frame:06d}.npz"


def write_checkpoint(out: Path, frame: int, particle_state: dict, meta: dict) -> Path:
    """Write a checkpoint atomically and keep only the newest few."""
    path = write_state(checkpoint_path(out, frame), particle_state, meta)
    for old in list_checkpoints(out)[:-KEEP]:
        old.unlink(missing_ok=True)
    return path


def write_state(path: Path, particle_state: dict, meta: dict) -> Path:
    """One checkpoint file at `path`, written atomically (`read_checkpoint` reads it)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_open(path) as f:
        np.savez(f, **particle_state, meta=np.array(json.dumps(meta)))
    return path


CHECKPOINT_NAME = re.compile(r"checkpoint_\d+\.npz")


def list_checkpoints(out: Path) -> list[Path]:
    """The finished checkpoints, oldest first: not the temporary file of one being written
    (`checkpoint_000006.tmp123.npz`, which a glob would also match)."""
    folder = Path(out) / CHECKPOINT_DIR
    return sorted(p for p in folder.glob("checkpoint_*.npz") if CHECKPOINT_NAME.fullmatch(p.name))


def read_checkpoint(path: Path) -> tuple[dict, dict]:
    with np.load(path) as z:
        state = {k: z[k] for k in z.files if k != "meta"}
        meta = json.loads(str(z["meta"]))
    return state, meta


class CheckpointUnreadable(ValueError):
    """No checkpoint of a run folder can be read."""


# what a truncated or overwritten .npz raises on reading
_DAMAGE = (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile)


def read_newest_checkpoint(out: Path, warn=None) -> tuple[Path, dict, dict]:
    """(path, arrays, meta) of the newest readable checkpoint of run folder `out`. An unreadable
    newest one is skipped for the previous one, and `warn(message)` names both files."""
    skipped: list[str] = []
    for path in reversed(list_checkpoints(out)):
        try:
            if not zipfile.is_zipfile(path):
                raise ValueError("not a .npz archive: truncated or overwritten")
            arrays, meta = read_checkpoint(path)
        except _DAMAGE as exc:
            skipped.append(f"{path} ({exc})")
            continue
        if skipped and warn is not None:
            warn(f"checkpoint {'; '.join(skipped)} is unreadable; resuming from the previous "
                 f"one, {path}")
        return path, arrays, meta
    raise CheckpointUnreadable(f"{out}: no readable checkpoint: {'; '.join(skipped)}")


def scene_digest(scene_toml: str) -> str:
    """The hash of a resolved scene (its `scene.toml` text) that checkpoints carry, so that a
    resume can refuse a scene that was edited since."""
    return hashlib.sha256(scene_toml.encode()).hexdigest()
