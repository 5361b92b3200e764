"""The settled-atmosphere cache: one `.npz` file per set of inputs, named by their hash.

A settled atmosphere depends only on the domain, the walls, the air parameters, the model's
weight and `c_int`, the tolerance, the perturbation and the seed (SPEC §4). Files are written
atomically (a temporary file in the same folder, then `os.replace`), so a crashed or concurrent
writer never leaves a half-written file under the final name; a file that cannot be read or
whose stored inputs differ from the request is ignored and recomputed.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np

ENV = "KAZAKAMI_CACHE"


def default_cache_dir() -> Path:
    """`$KAZAKAMI_CACHE`, else `~/.cache/kazakami/settled`."""
    env = os.environ.get(ENV)
    return Path(env) if env else Path.home() / ".cache" / "kazakami" / "settled"


def resolve_cache_dir(cache_dir) -> Path | None:
    """`None` -> the default folder; `False` -> no cache; anything else -> that folder."""
    if cache_dir is False:
        return None
    if cache_dir is None:
        return default_cache_dir()
    return Path(cache_dir)


def key_of(inputs: dict) -> str:
    """A stable hash of JSON-able inputs (floats by their exact `repr`)."""
    text = json.dumps(inputs, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def path_for(folder: Path, inputs: dict) -> Path:
    return folder / f"settled-{key_of(inputs)}.npz"


def load(path: Path, inputs: dict) -> dict | None:
    """The stored arrays and numbers, or None when absent, unreadable or for other inputs."""
    try:
        with np.load(path, allow_pickle=False) as f:
            if json.loads(str(f["inputs"])) != json.loads(json.dumps(inputs)):
                return None
            return {name: f[name] for name in f.files if name != "inputs"}
    except (OSError, ValueError, KeyError, json.JSONDecodeError):
        return None


def save(path: Path, inputs: dict, **arrays) -> None:
    """Write `arrays` and the inputs to `path` atomically (creating the folder)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.stem + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, inputs=np.array(json.dumps(inputs, sort_keys=True)), **arrays)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
