"""Another commit's code beside this checkout's, for a before/after in one benchmark run.

`baseline_src(commit)` extracts the commit's `src/` (`git archive`, no worktree and no change to
the repository) into a folder under the system's temporary directory, named by the full hash
and reused by later runs, so that numba's cache of that code (keyed by its file paths) stays
warm too. A script then runs itself in a subprocess with `PYTHONPATH` pointing at that folder
(`baseline_env`), which takes precedence over the checkout's editable install.
"""

from __future__ import annotations

import io
import os
import subprocess
import tarfile
import tempfile
from pathlib import Path

from .machine import REPO


def resolve(commit: str) -> str:
    """The full hash of `commit` in this checkout's repository (raises if unknown)."""
    return subprocess.run(["git", "rev-parse", "--verify", f"{commit}^{{commit}}"], cwd=REPO,
                          capture_output=True, text=True, check=True).stdout.strip()


def baseline_src(commit: str) -> Path:
    """The `src/` folder of `commit`, extracted once into a temporary folder and reused."""
    sha = resolve(commit)
    root = Path(tempfile.gettempdir()) / f"kazakami-baseline-{sha[:12]}"
    src = root / "src"
    if (root / "COMPLETE").exists():
        return src
    tar = subprocess.run(["git", "archive", "--format=tar", sha, "src"], cwd=REPO,
                         capture_output=True, check=True).stdout
    root.mkdir(parents=True, exist_ok=True)
    with tarfile.open(fileobj=io.BytesIO(tar)) as t:
        t.extractall(root, filter="data")
    (root / "COMPLETE").write_text(sha + "\n")
    return src


def baseline_env(src: Path | None) -> dict:
    """The environment of a subprocess that imports kazakami from `src` (None: the checkout's)."""
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(src), *filter(None, [env.get("PYTHONPATH")])])
    return env
