"""What was measured where: the machine, the library versions, the numba threads and the code
(commit and a hash of the sources), so that figures from different runs can be told apart."""

from __future__ import annotations

import hashlib
import os
import platform
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
LSCPU_KEYS = ("Model name", "CPU(s)", "Thread(s) per core", "CPU MHz", "L3 cache", "L2 cache")


def _git(*argv: str, cwd: Path) -> str:
    try:
        return subprocess.run(["git", *argv], cwd=cwd, capture_output=True, text=True,
                              check=False).stdout.strip()
    except OSError:
        return ""


def machine_info() -> dict:
    """CPU model and count, Python, numba and numpy versions, the commit (marked when `src/`
    has uncommitted changes) and the load average now."""
    info = {"python": sys.version.split()[0], "platform": platform.platform(),
            "cpu_count": os.cpu_count(), "loadavg_start": list(os.getloadavg())}
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout
        for line in out.splitlines():
            k, _, v = line.partition(":")
            if k.strip() in LSCPU_KEYS:
                info["lscpu " + k.strip()] = v.strip()
    except OSError:
        pass
    try:
        import numba
        import numpy

        info["numba"] = numba.__version__
        info["numpy"] = numpy.__version__
    except ImportError:
        pass
    rev = _git("rev-parse", "--short", "HEAD", cwd=REPO)
    if rev:
        dirty = _git("status", "--porcelain", "--", "src", cwd=REPO)
        info["git"] = rev + (" (src has uncommitted changes)" if dirty else "")
    return info


def machine_line(m: dict) -> str:
    """One line naming the machine of `machine_info()`."""
    return (f"machine: {m.get('lscpu Model name', '?')}, {m.get('cpu_count')} CPUs, "
            f"python {m['python']}, numba {m.get('numba')}, numpy {m.get('numpy')}, "
            f"git {m.get('git', '?')}")


def code_fingerprint(skip: tuple[str, ...] = ("render", "settle")) -> dict:
    """The commit and a hash of the package's sources, without the sub-packages in `skip`
    (by default those a step does not use: rendering, and the settle, unused with
    `settle = "none"`); the package can change under a long benchmark."""
    import kazakami

    src = Path(kazakami.__file__).resolve().parent
    h = hashlib.sha1()
    for f in sorted(src.rglob("*.py")):
        if set(skip) & set(f.relative_to(src).parts):
            continue
        h.update(str(f.relative_to(src)).encode())
        h.update(f.read_bytes())
    return {"git": _git("rev-parse", "--short", "HEAD", cwd=src), "src_sha1": h.hexdigest()[:12]}


def threads_info() -> dict:
    """numba's configured and used thread counts and its threading layer ("not initialised"
    until a parallel kernel has run)."""
    import numba

    try:
        layer = numba.threading_layer()
    except ValueError:
        layer = "not initialised"
    return {"numba_num_threads_config": int(numba.config.NUMBA_NUM_THREADS),
            "numba_threads_used": int(numba.get_num_threads()), "threading_layer": layer}
