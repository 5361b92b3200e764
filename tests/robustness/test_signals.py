"""Ctrl-C (once or twice) and SIGTERM while a run steps: 130 or 143, a checkpoint, no temporary
file, no traceback, and a resume that finishes."""

import os
import signal
import time

import pytest
from robustness_helpers import SIGINT, SIGTERM, kazakami, start, stop, tiny_scene, wait_for

from kazakami import interrupts
from kazakami.io.checkpoint import list_checkpoints


@pytest.mark.parametrize("signals, status", [((SIGTERM,), 143), ((SIGINT, SIGINT), 130)])
def test_a_signal_while_stepping_stops_cleanly(tmp_path, signals, status):
    out = tmp_path / "run"
    proc = start("run", tiny_scene(tmp_path), "-o", out, "-q", "--duration", "1")
    wait_for(out / "frames" / "frame_000003.npz", proc)
    code, err = stop(proc, *signals)
    assert code == status, err
    assert "Traceback" not in err
    assert list_checkpoints(out)
    assert not list(out.rglob("*.tmp*")) and not (out / ".kazakami.lock").exists()
    code, err = kazakami("run", "--resume", out, "-q")
    assert code == 0, err


def test_a_swallowed_ctrl_c_still_stops_the_run_loop():
    """A C extension may swallow the KeyboardInterrupt (numba turns it into a SystemError):
    the signal is recorded, and the run loop's stop request is set from the start."""
    previous = interrupts.install()
    try:
        try:
            os.kill(os.getpid(), SIGINT)
            time.sleep(1)  # the handler raises here
        except KeyboardInterrupt as exc:
            swallowed = SystemError("returned a result with an exception set")
            swallowed.__cause__ = exc
        assert interrupts.interruption(swallowed) is swallowed.__cause__
        with interrupts.graceful_stop() as request:
            assert request and request.name == "SIGINT"
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
