"""What an export can fail on, and the optional libraries it needs (`kazakami[export]`)."""

from __future__ import annotations

import importlib
import os


class ExportError(Exception):
    """Bad input for an export (no run, bad --frames, --format or --voxel-size, ids that do not
    fit the format). The CLI prints the message and exits with status 2."""


class MissingLibrary(ExportError):
    """A format's library is not installed. The CLI exits with status 1."""


def require(module: str, package: str, fmt: str):
    """Import `module` (from pip `package`) for `--format fmt`, or raise `MissingLibrary`."""
    # quadrants (under xuvdb) prints a version banner on stdout when imported unless told not to
    os.environ.setdefault("ENABLE_QUADRANTS_HEADER_PRINT", "false")
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingLibrary(
            f"--format {fmt} needs the {package} package ({exc}); install it with "
            "pip install 'kazakami[export]'") from None
