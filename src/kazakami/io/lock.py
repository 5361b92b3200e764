"""One run per output folder: an exclusive lock file, `OUT/.kazakami.lock`.

The lock is an `flock` on the file, so the kernel releases it when its process ends, however it
ends (a SIGKILL included); the file's content (pid, host, start time) only names the holder in
messages. A file left by a killed run is taken over (the message says it was stale). The file
is checked to be the one on disk after locking, so a holder that removes it on release cannot
let two runs in.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import socket
import time
from pathlib import Path

LOCK_NAME = ".kazakami.lock"


class FolderLocked(ValueError):
    """Another live process holds the folder's lock."""


def _holder_text(info: dict) -> str:
    start = info.get("start")
    when = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(start)) if start else "?"
    return f"pid {info.get('pid', '?')} on {info.get('host', '?')}, started {when}"


def _read(fd: int) -> dict:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        return json.loads(os.read(fd, 4096).decode() or "{}")
    except (OSError, ValueError):
        return {}


class RunLock:
    """`with RunLock(out, command) as lock:` holds `out`'s lock; `lock.stale` describes a lock
    file left by a process that is gone (None when there was none)."""

    def __init__(self, folder: Path, command: str = "run"):
        self.path = Path(folder) / LOCK_NAME
        self.command = command
        self.stale: str | None = None
        self._fd: int | None = None

    def __enter__(self) -> RunLock:
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = _read(fd)
                os.close(fd)
                raise FolderLocked(
                    f"{self.path.parent}: another kazakami {holder.get('command', 'run')} is "
                    f"using this folder ({_holder_text(holder)}); wait for it to end, or "
                    "choose another -o folder") from None
            except BaseException:
                os.close(fd)
                raise
            try:  # the file may have been removed and replaced since we opened it
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        earlier = _read(fd)
        if earlier:
            self.stale = _holder_text(earlier)
        me = {"pid": os.getpid(), "host": socket.gethostname(), "start": time.time(),
              "command": self.command}
        os.ftruncate(fd, 0)
        os.lseek(fd, 0, os.SEEK_SET)
        os.write(fd, json.dumps(me).encode())
        self._fd = fd
        return self

    def __exit__(self, *exc) -> None:
        if self._fd is None:
            return
        with contextlib.suppress(FileNotFoundError):
            self.path.unlink()
        os.close(self._fd)
        self._fd = None
