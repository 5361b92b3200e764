"""Reading run folders: scene, frames, log, summary and the unfinished-run rule."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kazakami.analysis.errors import AnalysisError
from kazakami.analysis.runs import read_fields, read_run


def test_read_run_gives_scene_frames_log_and_summary(runs):
    run = read_run(runs["wide"])
    summary = json.loads((runs["wide"] / "summary.json").read_text())
    assert run.label == "wide" and run.name == "demo"
    assert run.fps == 10.0 and run.air_temperature == 288.0
    assert [(e.count, e.velocity) for e in run.explosions] == [(100, (0.0, 1.0, 0.0))]
    assert run.explosions[0].position == (2.0, 1.0, 2.0)
    assert [n for n, _ in run.frames] == [0, 1, 2, 3, 4]
    assert np.allclose(run.domain_size, summary["domain_size"])
    assert run.domain_size[0] > 7.5 and run.domain_size[1] < 4.5
    assert run.finished
    assert run.steps == summary["steps"] and run.wall_time == summary["wall_time"]
    assert run.log["step"][-1] == summary["steps"]
    assert run.log["wall_time"][-1] <= summary["wall_time"]


def test_read_fields_reads_only_the_named_fields(runs):
    path = runs["small"] / "frames" / "frame_000004.npz"
    fields = read_fields(path, ["kind", "time"])
    assert set(fields) == {"kind", "time"}
    assert float(fields["time"]) == pytest.approx(0.4)
    assert np.count_nonzero(fields["kind"] == 1) == 100
    with pytest.raises(AnalysisError, match="lacks nope"):
        read_fields(path, ["kind", "nope"])


def test_unfinished_runs_are_refused_unless_allowed(run_copy):
    no_summary = run_copy("small", "no-summary")
    (no_summary / "summary.json").unlink()
    with pytest.raises(AnalysisError, match=r"no-summary is unfinished \(has no summary.json\)"):
        read_run(no_summary)
    run = read_run(no_summary, allow_unfinished=True)
    assert not run.finished
    assert run.steps == int(run.log["step"][-1]) and run.steps > 10
    assert run.wall_time == run.log["wall_time"][-1]

    stopped = run_copy("small", "stopped")
    summary = json.loads((stopped / "summary.json").read_text())
    (stopped / "summary.json").write_text(json.dumps({**summary, "interrupted": True}))
    with pytest.raises(AnalysisError, match="stopped is unfinished \\(was interrupted\\)"):
        read_run(stopped)


def test_missing_folder_scene_or_frames_name_the_folder(tmp_path, run_copy):
    with pytest.raises(AnalysisError, match=r"run folder not found: .*nowhere"):
        read_run(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(AnalysisError, match=r"no scene.toml in .*empty"):
        read_run(tmp_path / "empty")
    frameless = run_copy("small", "frameless")
    for f in (frameless / "frames").iterdir():
        f.unlink()
    with pytest.raises(AnalysisError, match=r"no frames in .*frameless"):
        read_run(frameless)
