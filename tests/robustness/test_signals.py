"""Ctrl-C (once or twice) and SIGTERM while a run steps: 130 or 143, a checkpoint, no temporary
file, no traceback, and a resume that finishes."""

import pytest
from robustness_helpers import SIGINT, SIGTERM, kazakami, start, stop, tiny_scene, wait_for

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
