"""`kazakami export` as a user runs it: what it writes, and one-line errors for bad input."""

from __future__ import annotations

import shutil
import subprocess
import sys

import numpy as np
import pytest

from kazakami.cli import main
from kazakami.export import ExportError, MissingLibrary, export_run
from kazakami.export import errors as export_errors
from kazakami.io.frames import list_frames, read_frame


def kazakami(*args):
    return subprocess.run([sys.executable, "-m", "kazakami.cli", *args], capture_output=True,
                          text=True, timeout=300)


def test_every_frame_of_each_format_is_written(run_dir, exported):
    numbers = [int(p.stem[-6:]) for p in list_frames(run_dir)]
    assert [p.name for p in exported["usd"]] == ["blast.usdc"]
    for fmt, suffix in (("vdb", ".vdb"), ("ply", ".ply")):
        assert [p.name for p in exported[fmt]] == [f"blast_{n:04d}{suffix}" for n in numbers]
    assert [p.name for p in exported["vtk"]] == [
        *(f"blast_{n:04d}.vtp" for n in numbers), "blast.pvd"]
    for paths in exported.values():
        folder = paths[0].parent
        assert not [p for p in folder.iterdir() if ".tmp" in p.name]  # atomic writes


def test_the_usd_stage_is_y_up_in_metres(exported):
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(str(exported["usd"][0]))
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.y
    assert UsdGeom.GetStageMetersPerUnit(stage) == 1.0  # unset, USD reads 0.01: centimetres


def test_cli_writes_the_chosen_frames_and_prints_lines_not_carriage_returns(run_dir, tmp_path):
    result = kazakami("export", str(run_dir), "--format", "ply", "--frames", "1:3",
                      "-o", str(tmp_path))
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["blast_0001.ply", "blast_0002.ply"]
    assert "\r" not in result.stderr  # not a terminal: the bar prints plain lines
    assert "export ply blast" in result.stderr and "2/2" in result.stderr


@pytest.mark.parametrize(("args", "names"), [
    (["--format", "obj"], "--format"),
    ([], "--format"),
    (["--format", "vdb", "--voxel-size", "0"], "--voxel-size"),
    (["--format", "usd", "--voxel-size", "0.2"], "--voxel-size"),
    (["--format", "vdb", "--air"], "--air"),
    (["--format", "usd", "--frames", "7:x"], "--frames"),
    (["--format", "usd", "--frames", "99"], "frame 99"),
])
def test_bad_input_exits_2_with_one_line_naming_the_flag(run_dir, tmp_path, capsys, args,
                                                         names):
    assert main(["export", str(run_dir), "-o", str(tmp_path / "out"), *args]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("kazakami: error: ") and names in lines[0]
    assert not (tmp_path / "out").exists()  # nothing written


def test_a_missing_run_or_an_output_that_is_a_file_exits_2(run_dir, tmp_path, capsys):
    assert main(["export", str(tmp_path / "nope"), "--format", "usd"]) == 2
    assert "run folder not found" in capsys.readouterr().err
    (tmp_path / "file").write_text("x")
    assert main(["export", str(run_dir), "--format", "usd", "-o", str(tmp_path / "file")]) == 2
    assert "-o" in capsys.readouterr().err


def test_ply_refuses_ids_that_do_not_fit_int32(run_dir, tmp_path):
    run = tmp_path / "big-ids"
    shutil.copytree(run_dir, run, ignore=shutil.ignore_patterns("export"))
    last = list_frames(run)[-1]
    frame = read_frame(last)
    frame["id"] = frame["id"] + 2**31
    np.savez(last, **frame)
    with pytest.raises(ExportError, match=r"int32.*frame 4"):
        export_run(run, "ply", frames="4", output=tmp_path / "out", progress=False)
    # int64 formats take them
    assert export_run(run, "vtk", frames="4", output=tmp_path / "out", progress=False)


def test_a_missing_library_names_the_extra(run_dir, tmp_path, monkeypatch):
    real = export_errors.importlib.import_module

    def without_plyfile(name, *args):
        if name == "plyfile":
            raise ImportError("No module named 'plyfile'")
        return real(name, *args)

    monkeypatch.setattr(export_errors.importlib, "import_module", without_plyfile)
    with pytest.raises(MissingLibrary, match=r"plyfile.*kazakami\[export\]"):
        export_run(run_dir, "ply", output=tmp_path, progress=False)
