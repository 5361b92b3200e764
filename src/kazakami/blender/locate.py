"""Which Blender renders for kazakami: `--blender PATH`, else `$KAZAKAMI_BLENDER`, else a
`blender` on PATH, else a Python with the bpy module in a `.venv-blender` (the one `.ci/run`
makes) of the current folder or of kazakami's source checkout. A path whose name contains
"python" is run as a Python that imports bpy; any other as the blender program."""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from pathlib import Path

from ..cli_errors import BadInput

ENV = "KAZAKAMI_BLENDER"
VENV_PYTHON = Path(".venv-blender") / "bin" / "python"
CHECKOUT = Path(__file__).resolve().parents[3]  # src/kazakami/blender -> the repository
HOW = ("no Blender found for --engine cycles: install Blender 4.2 or later "
       "(https://www.blender.org/download/) and put 'blender' on PATH, or give --blender PATH "
       f"or ${ENV} (a blender program, or a Python with bpy: python3 -m venv .venv-blender && "
       ".venv-blender/bin/pip install bpy==5.0.1)")


class NoBlender(Exception):
    """No Blender to be found; the message says how to get one (exit status 1)."""


@dataclass(frozen=True)
class Blender:
    path: Path
    is_python: bool  # a Python that imports bpy, not the blender program

    def command(self, script: Path, *args: str) -> list[str]:
        """The command line that runs `script` with `args` in this Blender, without a window."""
        if self.is_python:
            return [str(self.path), str(script), *args]
        return [str(self.path), "--background", "--factory-startup", "--python", str(script),
                "--", *args]


def _named(text: str, source: str) -> Blender:
    found = shutil.which(text) or (text if Path(text).is_file() else None)
    if found is None:
        raise BadInput(f"{source} {text}: no such program; valid: a blender program, or a "
                       "Python with bpy (e.g. .venv-blender/bin/python)")
    path = Path(found).absolute()
    return Blender(path, "python" in path.name.lower())


def find_blender(given: str | None = None) -> Blender:
    """The Blender to use (module docstring); `BadInput` when `given` or `$KAZAKAMI_BLENDER`
    names nothing, `NoBlender` when none is found."""
    if given:
        return _named(given, "--blender")
    if os.environ.get(ENV):
        return _named(os.environ[ENV], ENV)
    on_path = shutil.which("blender")
    if on_path:
        return Blender(Path(on_path), False)
    for python in (Path.cwd() / VENV_PYTHON, CHECKOUT / VENV_PYTHON):
        if python.is_file():
            return Blender(python.absolute(), True)
    raise NoBlender(HOW)
