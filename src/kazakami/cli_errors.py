"""How the command line answers a failure: one line on stderr per problem, and an exit status.

- 2, bad input: `kazakami: error: KEY: what is wrong; what is valid` (a scene key, a flag, an
  output folder, a size guard). Nothing was run.
- 1, a failure: an I/O error naming the path, a blow-up, anything unexpected (one line, no
  traceback; `KAZAKAMI_TRACEBACK=1` prints it too).
- 130 and 143: stopped by Ctrl-C and by SIGTERM (`kazakami.interrupts`).
"""

from __future__ import annotations

import os
import sys
import traceback

BAD_INPUT, FAILURE = 2, 1


class BadInput(ValueError):
    """Bad input that a command finds itself (a flag's value)."""


def _bad_input_types() -> tuple[type, ...]:
    # imported here, not at the top: the CLI imports this module first, before it knows which
    # command (and so which subsystems, numba and dask among them) it will load
    from .analysis.errors import AnalysisError
    from .executor import ExecutorError
    from .experiment.execute import ExperimentError
    from .experiment.sweep import SweepError
    from .io.checkpoint import CheckpointUnreadable
    from .io.errors import RunFolderError
    from .io.output_folder import OutputFolderError
    from .scene import SceneError
    from .size_guard import TooLarge

    return (BadInput, SceneError, OutputFolderError, CheckpointUnreadable, TooLarge,
            RunFolderError, AnalysisError, ExperimentError, ExecutorError, SweepError)


def error(message: str, status: int) -> int:
    for line in str(message).splitlines() or [""]:
        if line.strip():
            print(f"kazakami: error: {line.strip()}", file=sys.stderr)
    return status


def answer(exc: Exception) -> int:
    """Print `exc` as `kazakami: error: ...` and return its exit status."""
    from .scene import SceneError  # lazy for start-up time, as in `_bad_input_types`
    from .stability import Unstable

    if os.environ.get("KAZAKAMI_TRACEBACK"):
        traceback.print_exception(exc)
    if isinstance(exc, SceneError):  # one line per problem; a flag's problem names the flag
        for p in exc.problems:
            error(p if p.startswith("--") else f"{exc.source}: {p}", BAD_INPUT)
        return BAD_INPUT
    if isinstance(exc, _bad_input_types()):
        return error(str(exc), BAD_INPUT)
    if isinstance(exc, Unstable):
        return error(str(exc), FAILURE)
    if isinstance(exc, OSError):
        where = exc.filename if exc.filename is not None else ""
        what = exc.strerror or str(exc) or type(exc).__name__
        return error(f"{where}: {what}" if where else what, FAILURE)
    if isinstance(exc, MemoryError):
        return error(f"out of memory ({exc or 'MemoryError'}): make the scene or image smaller",
                     FAILURE)
    return error(f"internal error: {type(exc).__name__}: {exc} (KAZAKAMI_TRACEBACK=1 shows "
                 "where; please report it)", FAILURE)
