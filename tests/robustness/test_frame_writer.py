"""Frames written by the background `FrameWriter`: a run killed or stopped loses nothing that
the log says was written, and its resume is bit for bit the run that was not stopped."""

import threading

import numpy as np
import pytest
from frame_checks import assert_same_frames
from robustness_helpers import (
    SIGKILL,
    SIGTERM,
    TINY,
    kazakami,
    start,
    stop,
    tiny_scene,
    wait_for,
)

from kazakami.io import frames as frames_module
from kazakami.io.frames import FrameLayout, FrameWriter, read_frame

LONG = (TINY.replace("duration = 0.2", "duration = 1.0", 1)
        .replace("checkpoint_every = 2", "checkpoint_every = 4\nair_every = 3"))
FPS = 30  # the schema's default


def _logged_frames(out):
    """The frames that the log on disk says were written: every frame time its rows reached
    (a row cut short by the kill does not count)."""
    lines = (out / "log.csv").read_text().splitlines(keepends=True)
    rows = [line for line in lines[1:] if line.endswith("\n")]
    if not rows:
        return []
    column = lines[0].split(",").index("time")
    t = float(rows[-1].split(",")[column])
    return list(range(int(np.floor(t * FPS + 1e-9)) + 1))


@pytest.fixture(scope="module")
def whole_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("whole")
    code, err = kazakami("run", tiny_scene(folder, LONG), "-o", folder / "run", "-q")
    assert code == 0, err
    return folder / "run"


@pytest.mark.parametrize("signal", [SIGKILL, SIGTERM])
def test_a_killed_or_stopped_run_keeps_every_logged_frame_and_resumes_bit_for_bit(
        tmp_path, whole_run, signal):
    out = tmp_path / "run"
    proc = start("run", tiny_scene(tmp_path, LONG), "-o", out, "-q")
    wait_for(out / "frames" / "frame_000009.npz", proc)
    stop(proc, signal)
    logged = _logged_frames(out)
    assert len(logged) >= 5  # the rows of the last frame may still have been on their way
    for k in logged:  # each one complete and readable
        frame = read_frame(out / "frames" / f"frame_{k:06d}.npz")
        assert abs(float(frame["time"]) - k / FPS) < 1e-9
    code, err = kazakami("run", "--resume", out, "-q")
    assert code == 0, err
    assert_same_frames(out, whole_run)
    assert not list(out.rglob("*.tmp*"))


class _Log:
    def __init__(self):
        self.rows, self.flushed = [], []

    def write(self, row):
        self.rows.append(row)

    def flush(self):
        self.flushed = list(self.rows)


class _Particles:
    def __init__(self, n=50):
        g = np.random.default_rng(0)
        self.position = g.normal(size=(n, 3))
        self.velocity = g.normal(size=(n, 3))
        self.temperature = np.full(n, 300.0)
        self.radius = np.full(n, 0.1)
        self.kind = np.zeros(n, np.uint8)
        self.id = np.arange(n)
        self.pending = np.zeros(n, bool)


def test_rows_reach_the_log_only_after_the_frames_before_them(tmp_path, monkeypatch):
    gate = threading.Event()
    save = frames_module.save_frame

    def slow_save(*a, **kw):
        gate.wait(10)
        return save(*a, **kw)

    monkeypatch.setattr(frames_module, "save_frame", slow_save)
    log = _Log()
    writer = FrameWriter(tmp_path, FrameLayout(), log)
    p = _Particles()
    writer.row({"step": 1})
    writer.frame(1, p, 0.1, 1, (1.0, 1.0, 1.0))
    p.position[:] = 0.0  # the frame was copied when it was handed over
    writer.row({"step": 2})
    assert log.flushed == []  # frame 1 waits, so does the row after it
    gate.set()
    writer.drain()
    assert log.flushed == [{"step": 1}, {"step": 2}]
    assert np.any(read_frame(tmp_path / "frames" / "frame_000001.npz")["position"] != 0.0)
    writer.close()


def test_an_error_in_the_writer_is_raised_by_the_next_call(tmp_path, monkeypatch):
    def broken(*a, **kw):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(frames_module, "save_frame", broken)
    writer = FrameWriter(tmp_path, FrameLayout(), _Log())
    writer.frame(1, _Particles(), 0.1, 1, (1.0, 1.0, 1.0))
    with pytest.raises(OSError, match="No space"):
        writer.drain()
    with pytest.raises(OSError):
        writer.close()
