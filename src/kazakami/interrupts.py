"""Ctrl-C and SIGTERM: a clean stop with one exit status each (130 and 143).

Outside a run loop both signals raise (`KeyboardInterrupt`, or `Terminated` for SIGTERM, which
is one), so that `finally` blocks restore a replaced run and remove temporary files wherever
the signal lands: start-up, compiling, the settle, rendering. Inside a run loop
`graceful_stop()` turns the first signal into a request that the loop honours after the
current step, with a checkpoint; a second signal raises at once.

Every signal is also recorded: a C extension that swallows the KeyboardInterrupt (one does,
now and then, while the numba kernels load) cannot lose it, since `graceful_stop` honours a
recorded signal as soon as the run loop starts.
"""

from __future__ import annotations

import signal
from contextlib import contextmanager

STATUS = {signal.SIGINT: 130, signal.SIGTERM: 143}  # 128 + the signal number, as shells report


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C so that the same clean-up runs."""


_received: list[int] = []  # signals since `install()`, in order


def _raise(signum, frame):
    _received.append(signum)
    raise Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


def install() -> dict:
    """Let SIGINT raise `KeyboardInterrupt` and SIGTERM `Terminated` (Python's default would end
    the process at once), recording both; returns the previous handlers."""
    _received.clear()
    return {s: signal.signal(s, _raise) for s in STATUS}


def exit_status(exc: BaseException) -> int:
    return STATUS[signal.SIGTERM] if isinstance(exc, Terminated) else STATUS[signal.SIGINT]


def interruption(exc: BaseException) -> KeyboardInterrupt | None:
    """The Ctrl-C or SIGTERM behind `exc`: itself, or the one a numba kernel turned into
    `SystemError: ... returned a result with an exception set`."""
    while exc is not None:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        exc = exc.__cause__ or exc.__context__
    return None


class StopRequest:
    """Set by the first Ctrl-C or SIGTERM inside `graceful_stop`; `signum` says which."""

    def __init__(self):
        self.signum: int | None = None

    def __bool__(self) -> bool:
        return self.signum is not None

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name if self else ""


@contextmanager
def graceful_stop():
    """Yield a `StopRequest`: the first SIGINT or SIGTERM sets it, a second one raises."""
    request = StopRequest()
    if _received:  # a signal arrived before, and its exception was swallowed on the way
        request.signum = _received[-1]

    def _on_signal(signum, frame):
        if request:
            _raise(signum, frame)
        _received.append(signum)
        request.signum = signum

    previous = {}
    try:
        for s in STATUS:
            previous[s] = signal.signal(s, _on_signal)
    except ValueError:  # not the main thread: signals stay as they are
        pass
    try:
        yield request
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
