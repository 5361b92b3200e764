"""Atomic file writes: a crash or Ctrl-C never leaves a half-written file under its real name."""

from __future__ import annotations

import os
import re
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def atomic_path(path: Path):
    """A temporary sibling of `path` with the same suffix, for writers that open the file
    themselves and pick its format by the suffix (USD, OpenVDB); on success fsync it and rename
    it over `path`; on failure remove it."""
    path = Path(path)
    tmp = path.with_name(f"{path.stem}.tmp{os.getpid()}{path.suffix}")
    try:
        yield tmp
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


@contextmanager
def atomic_open(path: Path, mode: str = "wb"):
    """Open a temporary sibling of `path` for writing (see `atomic_path`)."""
    with atomic_path(path) as tmp, open(tmp, mode) as f:
        yield f


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True


def remove_stale_temporaries(folder: Path) -> list[Path]:
    """Remove the temporary files (`STEM.tmpPID.SUFFIX`) that `atomic_path` left in `folder`
    when its process was killed (the pid is no longer running); returns them."""
    removed = []
    for tmp in Path(folder).glob("*.tmp[0-9]*"):
        pid = re.match(r"\d*", tmp.name.rpartition(".tmp")[2]).group()  # NAME.tmpPID[.suffix]
        if pid and int(pid) != os.getpid() and not _alive(int(pid)):
            tmp.unlink(missing_ok=True)
            removed.append(tmp)
    return removed
