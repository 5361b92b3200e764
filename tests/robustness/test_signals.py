"""Ctrl-C (once or twice) and SIGTERM while a run steps: 130 or 143, a checkpoint, no temporary
file, no traceback, and a resume that finishes."""

import os
import signal
import sys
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


@pytest.mark.parametrize("main_result, status", [(0, 0), (KeyboardInterrupt(), 130)])
def test_a_signal_after_the_command_cannot_change_the_exit(monkeypatch, main_result, status):
    """A signal's handler runs between two statements: one that fires while `entry` ignores
    the signals (after `main` restored its handlers) must not escape, which would end the
    process by SIGINT (-2) instead of with the command's status."""
    from kazakami import cli

    def fake_main():
        if isinstance(main_result, BaseException):
            raise main_result
        return main_result

    calls = []

    def fake_signal(signum, handler):  # the first call is interrupted, as by a pending Ctrl-C
        calls.append(signum)
        if len(calls) == 1:
            raise KeyboardInterrupt

    monkeypatch.setattr(cli, "main", fake_main)
    monkeypatch.setattr(signal, "signal", fake_signal)
    monkeypatch.setattr(cli, "_leave", sys.exit)  # in-process: not os._exit (the test below)
    try:
        with pytest.raises(SystemExit) as exit_:
            cli.entry()
    except KeyboardInterrupt:
        pytest.fail("a KeyboardInterrupt escaped entry()")
    assert exit_.value.code == status
    assert calls[-2:] == [signal.SIGINT, signal.SIGTERM]  # both ignored in the end


def test_a_ctrl_c_caught_after_a_c_level_eval_still_exits_130(tmp_path):
    """Run with `python -m` (as these tests run kazakami), CPython ends the process by SIGINT
    (-2), whatever the exit status, once a KeyboardInterrupt has left a C-level `PyRun_*`
    evaluation, even one caught later in Python (as a Ctrl-C inside an extension's import can
    be): `entry` exits a stop with 130."""
    import subprocess

    script = tmp_path / "stop_after_eval.py"
    script.write_text(
        "import ctypes\n"
        "from kazakami import cli\n"
        "def fake_main():\n"
        "    run = ctypes.pythonapi.PyRun_String\n"
        "    run.restype = ctypes.py_object\n"
        "    run.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.py_object, ctypes.py_object]\n"
        "    try:\n"
        "        run(b'raise KeyboardInterrupt', 257, {}, {})  # 257: Py_file_input\n"
        "    except KeyboardInterrupt:\n"
        "        return cli._stopped(130)\n"
        "cli.main = fake_main\n"
        "cli.entry()\n")
    proc = subprocess.run([sys.executable, "-m", script.stem], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 130, proc.stderr
    assert "stopped by Ctrl-C" in proc.stderr
