"""``kazakami compare`` end to end on tiny real runs, and its bad-input exits."""

from __future__ import annotations

import csv
import json
import re

import pytest

from kazakami.cli import main


def test_compare_end_to_end(runs, tmp_path, capsys):
    out = tmp_path / "cmp"
    status = main(["compare", str(runs["small"]), str(runs["wide"]), "-o", str(out),
                   "--after", "0.1", "--labels", "a,b", "--voxel", "0.5", "-q"])
    assert status == 0, capsys.readouterr().err
    for name in ("report.md", "metrics.json", "metrics.csv", "backflow.png",
                 "flame_front.png", "air_velocity.png", "discrepancy.png", "sheet.png"):
        assert (out / name).stat().st_size > 0, name
    data = json.loads((out / "metrics.json").read_text())
    assert data["reference"] == "b" and data["settings"]["voxel"] == 0.5
    with open(out / "metrics.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["label"], r["reference"]) for r in rows] == [("a", "False"), ("b", "True")]
    assert float(rows[1]["discrepancy_avg"]) == 0.0
    assert 0.0 < float(rows[0]["discrepancy_avg"]) < 1.0


def test_default_folder_and_reference_flag(runs, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    status = main(["compare", str(runs["small"]), str(runs["wide"]), "--reference",
                   str(runs["small"]), "--no-sheets", "--after", "0.1", "--direction", "x+"])
    assert status == 0
    assert "reference small; wrote compare/report.md" in capsys.readouterr().out
    data = json.loads((tmp_path / "compare" / "metrics.json").read_text())
    assert data["reference"] == "small" and data["settings"]["direction"] == "x+"
    assert not (tmp_path / "compare" / "sheet.png").exists()


def _unfinished(runs, run_copy):
    path = run_copy("small", "halfway")
    (path / "summary.json").unlink()
    return [str(path)], r"halfway is unfinished \(has no summary.json\)"


def _other_fps(runs, run_copy):
    path = run_copy("small", "fast")
    (path / "scene.toml").write_text(
        (path / "scene.toml").read_text().replace("fps = 10.0", "fps = 20.0"))
    return [str(runs["small"]), str(path)], "different fps: .*small at 10, .*fast at 20"


def _no_frames(runs, run_copy):
    path = run_copy("small", "blank")
    for f in (path / "frames").iterdir():
        f.unlink()
    return [str(path)], "no frames in .*blank"


@pytest.mark.parametrize("make_case", [_unfinished, _other_fps, _no_frames])
def test_bad_runs_exit_2_naming_the_folder(make_case, runs, run_copy, tmp_path, capsys):
    args, message = make_case(runs, run_copy)
    out = tmp_path / "cmp"
    assert main(["compare", *args, "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("kazakami: error: ") and err.count("\n") == 1
    assert re.search(message, err), err
    assert not out.exists()


def test_missing_folder_unknown_reference_and_foreign_output(runs, tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", str(runs["small"]), str(tmp_path / "gone"), "-o", str(out)]) == 2
    assert "kazakami: error: run folder not found: " in capsys.readouterr().err
    assert main(["compare", str(runs["small"]), "--reference", "nope", "-o", str(out)]) == 2
    assert "--reference nope: not one of the compared runs" in capsys.readouterr().err
    assert not out.exists()
    out.mkdir()
    (out / "data.csv").write_text("1,2\n")
    assert main(["compare", str(runs["small"]), "-o", str(out)]) == 2
    assert f"report folder {out} is not empty" in capsys.readouterr().err
    assert [p.name for p in out.iterdir()] == ["data.csv"]


def test_align_flag(runs, tmp_path, capsys):
    out = tmp_path / "cmp"
    args = ["compare", str(runs["wide"]), str(runs["small"]), "-o", str(out), "--no-sheets",
            "--after", "0.1", "-q"]
    assert main([*args, "--align", "explosion"]) == 0, capsys.readouterr().err
    data = json.loads((out / "metrics.json").read_text())
    assert data["settings"]["align"] == "explosion"
    # both explosions at (2, 1, 2): nothing moves
    assert data["settings"]["common_region_lower"] == [0.0, 0.0, 0.0]
    assert [r["shift"] for r in data["runs"]] == [[0.0, 0.0, 0.0]] * 2
    assert "`--align explosion`" in (out / "report.md").read_text()
    with open(out / "metrics.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["flames_final"]) for r in rows] == [r["final"]["n_flame"]
                                                      for r in data["runs"]]

    assert main([*args]) == 0
    assert json.loads((out / "metrics.json").read_text())["settings"]["align"] == "origin"
    assert main([*args, "--align", "centre"]) == 2
    assert "--align: invalid choice: 'centre'" in capsys.readouterr().err
