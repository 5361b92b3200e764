"""The output folder of a run: one run at a time, and `--force` that loses nothing.

`claim(out, ...)` holds the folder's lock (`kazakami.io.lock`) for the whole run and:

- first repairs what a killed process left: a run that an interrupted `--force` had moved aside
  is put back (`REPLACED`), one that a finished `--force` was deleting is removed (`DISCARD`),
  and temporary files of dead processes are removed (`kazakami.io.atomic`);
- refuses a folder that holds a run, unless `force`; with `force` the earlier run's entries
  (`RUN_ENTRIES`) are moved into `OUT/.kazakami-replaced/`, and deleted only when the new run
  calls `commit()` (after its first frame and checkpoint). Any failure, Ctrl-C or SIGTERM
  before that puts the earlier run back; after a SIGKILL the next `claim` does.
"""

from __future__ import annotations

import os
import shutil
import sys
from contextlib import contextmanager
from pathlib import Path

from .atomic import remove_stale_temporaries
from .checkpoint import CHECKPOINT_DIR
from .frames import FRAME_DIR
from .lock import FolderLocked, RunLock

RUN_MARKERS = ("log.csv", FRAME_DIR, CHECKPOINT_DIR)  # a folder with any of these holds a run
RUN_ENTRIES = (*RUN_MARKERS, "scene.toml", "summary.json", "render", "movie.mp4")
REPLACED = ".kazakami-replaced"  # the earlier run, while a --force run starts
MOVED = ".complete"  # inside REPLACED: every entry was moved (the new run may have written)
DISCARD = ".kazakami-discard"  # the earlier run, being deleted after the new run's commit


class OutputFolderError(ValueError):
    """The output folder cannot be used as asked (it holds another run, or no run to resume,
    or another process is using it)."""


def holds_run(out: Path) -> bool:
    return any((Path(out) / m).exists() for m in RUN_MARKERS)


def _note(msg: str) -> None:
    print(f"kazakami: {msg}", file=sys.stderr)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif path.exists() or path.is_symlink():
        path.unlink()


def _restore(out: Path) -> None:
    """Put the earlier run in `out/REPLACED` back, removing what the new run wrote. Safe to
    repeat after an interruption: the marker goes only once the new run's entries are gone."""
    aside = out / REPLACED
    if (aside / MOVED).exists():  # every entry in `out` now is the new run's
        for name in RUN_ENTRIES:
            _remove(out / name)
        (aside / MOVED).unlink()
    for entry in aside.iterdir():
        os.replace(entry, out / entry.name)
    aside.rmdir()


def _discard(out: Path) -> None:
    if (out / REPLACED).exists():
        os.replace(out / REPLACED, out / DISCARD)  # one rename: a kill cannot undo the commit
    _remove(out / DISCARD)


def _recover(out: Path) -> None:
    if (out / DISCARD).exists():
        _remove(out / DISCARD)
        _note(f"removed {out / DISCARD}, a replaced run whose deletion was interrupted")
    if (out / REPLACED).exists():
        _restore(out)
        _note(f"restored the earlier run in {out}: a --force run that was to replace it was "
              "killed before its first frame")
    for folder in (out, out / FRAME_DIR, out / CHECKPOINT_DIR):
        remove_stale_temporaries(folder)


class Claim:
    """A claimed output folder; `commit()` deletes the run that `force` moved aside."""

    def __init__(self, out: Path):
        self.out = out
        self.replacing = False

    def commit(self) -> None:
        if self.replacing:
            _discard(self.out)
            self.replacing = False


@contextmanager
def claim(out: Path, *, force: bool = False, resume: bool = False, command: str = "run"):
    """Hold `out` for one run (see the module docstring); `resume` keeps the run that is there.

    Raises `OutputFolderError` for a folder that is in use, holds another run (without `force`),
    or is not a folder; OSError where it cannot be created or written."""
    out = Path(out)
    if resume and not out.is_dir():
        raise OutputFolderError(f"{out}: no such run folder to resume")
    if out.exists() and not out.is_dir():
        raise OutputFolderError(f"{out}: exists and is not a folder; choose another -o folder")
    out.mkdir(parents=True, exist_ok=True)
    try:
        lock = RunLock(out, command)
        lock.__enter__()
    except FolderLocked as exc:
        raise OutputFolderError(str(exc)) from None
    try:
        if lock.stale:
            _note(f"{out}: took over a stale lock ({lock.stale}, no longer running)")
        _recover(out)
        held = Claim(out)
        taken = holds_run(out) or (out / "scene.toml").exists()  # a run's, or the user's
        if not resume and taken:
            if not force:
                what = ("a run; use --resume to continue it," if holds_run(out) else
                        "a scene.toml that a run would overwrite; use")
                raise OutputFolderError(f"{out}: already holds {what} --force to replace it, "
                                        "or choose another -o folder")
            aside = out / REPLACED
            aside.mkdir()
            for name in RUN_ENTRIES:
                if (out / name).exists() or (out / name).is_symlink():
                    os.replace(out / name, aside / name)
            (aside / MOVED).touch()
            held.replacing = True
        try:
            yield held
        except BaseException:
            if held.replacing:
                _restore(out)
                _note(f"{out}: the earlier run is back in place (the new run did not start)")
            raise
        held.commit()
    finally:
        lock.__exit__(None, None, None)
