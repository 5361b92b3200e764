"""A tiny scene and real `kazakami` subprocesses for the robustness tests."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

TINY = """schema_version = 1
[scene]
name = "tiny"
duration = 0.2
[domain]
size = [3.0, 3.0, 3.0]
[air]
settle = "none"
[[explosion]]
position = [1.5, 1.0, 1.5]
count = 100
duration = 0.1
radius = 0.5
[output]
checkpoint_every = 2
"""


def tiny_scene(folder: Path, text: str = TINY) -> Path:
    path = Path(folder) / "tiny.toml"
    path.write_text(text)
    return path


def start(*args: str) -> subprocess.Popen:
    """`kazakami ARGS` in a subprocess, its own process group (so a signal goes to it only)."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen([sys.executable, "-m", "kazakami.cli", *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            start_new_session=True)


def kazakami(*args: str, timeout: float = 300) -> tuple[int, str]:
    """Run `kazakami ARGS` to its end: (exit status, stderr)."""
    proc = start(*args)
    _, err = proc.communicate(timeout=timeout)
    return proc.returncode, err


def wait_for(path: Path, proc: subprocess.Popen, timeout: float = 240) -> None:
    """Until `path` exists (the process must still be running)."""
    deadline = time.time() + timeout
    while not Path(path).exists():
        assert proc.poll() is None, proc.communicate()
        assert time.time() < deadline, f"{path} never appeared"
        time.sleep(0.01)


def stop(proc: subprocess.Popen, *signals: int, timeout: float = 240) -> tuple[int, str]:
    """Send `signals` (a short pause between them) and wait: (exit status, stderr)."""
    for s in signals:
        proc.send_signal(s)
        time.sleep(0.05)
    _, err = proc.communicate(timeout=timeout)
    return proc.returncode, err


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file of a run folder (relative path -> bytes), hidden ones included."""
    folder = Path(folder)
    return {str(p.relative_to(folder)): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


SIGINT, SIGTERM, SIGKILL = signal.SIGINT, signal.SIGTERM, signal.SIGKILL
