"""Frame files: which particles each frame holds ([output] air_every), compression, the size
estimate, old frames without the flag, and progress bars that print lines in logs."""

from __future__ import annotations

import io
import json

import numpy as np

from kazakami.io.frames import FrameLayout, has_air, list_frames, read_frame, write_frame
from kazakami.particles import Particles
from kazakami.progress import progress_bar
from kazakami.scene.schema import Output


def test_air_goes_into_every_nth_frame_frame_zero_and_the_last():
    layout = FrameLayout(air_every=10, compress=True, n_frames=25)
    assert [i for i in range(26) if layout.has_air(i)] == [0, 10, 20, 25]
    assert layout.air_frames() == 4
    assert FrameLayout(air_every=5, n_frames=20).air_frames() == 5  # 0, 5, 10, 15, 20
    assert FrameLayout.of(Output(), 300) == FrameLayout(10, True, 300)  # the defaults


def test_expected_bytes_counts_full_and_flames_only_frames():
    every = FrameLayout(air_every=1, compress=False, n_frames=9).expected_bytes(1000, 100)
    some = FrameLayout(air_every=5, compress=False, n_frames=9).expected_bytes(1000, 100)
    # 10 full frames of 42 B a particle against 3 full and 7 flames-only ones
    assert every - some == 7 * 900 * 42


def _particles(n_air=50, n_flame=7):
    p = Particles(capacity=n_air + n_flame)
    rng = np.random.default_rng(1)
    n = n_air + n_flame
    p.add(position=rng.random((n, 3)), velocity=rng.random((n, 3)),
          temperature=np.r_[np.full(n_air, 288.0), np.full(n_flame, 1500.0)],
          mass=np.full(n, 0.025), kind=np.r_[np.zeros(n_air, int), np.ones(n_flame, int)])
    return p


def test_a_flames_only_frame_holds_the_flames_and_says_so(tmp_path):
    p = _particles()
    layout = FrameLayout(air_every=2, compress=True, n_frames=3)
    for i in range(4):
        write_frame(tmp_path, i, p, 0.1 * i, i, (1, 1, 1), layout)
    frames = [read_frame(path) for path in list_frames(tmp_path)]
    assert [has_air(f) for f in frames] == [True, False, True, True]
    assert len(frames[1]["kind"]) == 7 and np.all(frames[1]["kind"] == 1)
    np.testing.assert_array_equal(frames[1]["id"], frames[0]["id"][frames[0]["kind"] == 1])
    assert len(frames[2]["kind"]) == 57
    plain = write_frame(tmp_path / "plain", 0, p, 0.0, 0, (1, 1, 1), FrameLayout())
    np.testing.assert_array_equal(read_frame(plain)["position"], frames[0]["position"])
    assert list_frames(tmp_path)[0].stat().st_size < plain.stat().st_size  # compressed


def test_frames_without_the_flag_hold_every_particle(tmp_path):
    old = {"kind": np.zeros(3, np.uint8), "time": np.float64(0)}  # written before the flag
    np.savez(tmp_path / "frame_000000.npz", **old)
    assert has_air(read_frame(tmp_path / "frame_000000.npz"))


def test_progress_bars_print_lines_when_not_on_a_terminal():
    log = io.StringIO()
    for _ in progress_bar(range(5), file=log, desc="work"):
        pass
    text = log.getvalue()
    assert "\r" not in text
    lines = text.splitlines()
    assert lines[-1].startswith("work: 100%") and "5/5" in lines[-1]
    assert len(lines) <= 3  # the start, maybe one more, the end: not one line a step


def test_info_estimates_a_full_fig9a_run_under_3_gb_by_default(capsys):
    from kazakami.cli import main

    assert main(["info", "fig9a", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["output_estimate_bytes"] <= 3e9  # the target of issue 14
    assert main(["info", "fig9a", "--json", "--set", "output.air_every=1",
                 "--set", "output.compress=false"]) == 0
    every = json.loads(capsys.readouterr().out)
    particles = every["air"] + every["wall"] + every["flame"]
    assert every["output_estimate_bytes"] > 301 * particles * 42  # 42 B each, 301 frames
    assert main(["info", "fig9a"]) == 0
    assert "output       ~" in capsys.readouterr().out


def test_list_checkpoints_skips_one_being_written(tmp_path):
    """A checkpoint being written is a temporary sibling with the same suffix; listing it
    would hand a half-written file to a resume (seen under load in the killed-worker test)."""
    from kazakami.io.checkpoint import list_checkpoints

    folder = tmp_path / "checkpoints"
    folder.mkdir()
    for name in ("checkpoint_000004.npz", "checkpoint_000006.tmp22461.npz",
                 "checkpoint_000002.npz", "notes.npz"):
        (folder / name).write_bytes(b"")
    assert [p.name for p in list_checkpoints(tmp_path)] == ["checkpoint_000002.npz",
                                                           "checkpoint_000004.npz"]
