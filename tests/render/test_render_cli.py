"""The `kazakami render` / `kazakami sheet` commands, through register()."""

from __future__ import annotations

import argparse

import imageio.v2 as imageio
import imageio.v3 as iio
import numpy as np
import pytest

from kazakami.render import commands


def _parser():
    p = argparse.ArgumentParser(prog="kazakami")
    sub = p.add_subparsers(dest="command", required=True)
    commands.register(sub)
    return p


def _run(*argv):
    args = _parser().parse_args([str(a) for a in argv])
    return args.func(args)


def _movie_frames(path):
    reader = imageio.get_reader(str(path))
    try:
        return [np.asarray(f) for f in reader]
    finally:
        reader.close()


def test_render_writes_a_png_per_frame_and_a_movie(tiny_run, capsys):
    run = tiny_run(frames=4)
    # A frame still being written must be ignored.
    (run / "frames" / "frame_000004.npz.tmp").write_bytes(b"partial")
    (run / "frames" / "frame_000005.tmp.npz").write_bytes(b"partial")
    assert _run("render", run, "--width", 96, "--height", 54, "-q") == 0
    pngs = sorted((run / "render").glob("*.png"))
    assert [p.name for p in pngs] == [f"frame_{i:06d}.png" for i in range(4)]
    assert all(iio.imread(p).shape == (54, 96, 3) for p in pngs)
    frames = _movie_frames(run / "movie.mp4")
    assert len(frames) == 4
    assert frames[0].shape == (54, 96, 3)
    # The movie shows the pictures (up to compression).
    assert np.abs(frames[0].astype(int) - iio.imread(pngs[0]).astype(int)).mean() < 8


def test_render_settings_from_scene_and_frame_selection(tiny_run):
    run = tiny_run(frames=5, render_toml="[render]\nwidth = 64\nheight = 40\n")
    assert _run("render", run, "--frames", "1:5:2", "--no-movie", "-q") == 0
    pngs = sorted((run / "render").glob("*.png"))
    assert [p.name for p in pngs] == ["frame_000001.png", "frame_000003.png"]
    assert iio.imread(pngs[0]).shape == (40, 64, 3)
    assert not (run / "movie.mp4").exists()


def test_render_camera_and_look_flags(tiny_run):
    run = tiny_run(frames=1)
    base = ["render", run, "--width", 64, "--height", 36, "--no-movie", "-q"]
    assert _run(*base) == 0
    front = iio.imread(run / "render" / "frame_000000.png")
    assert _run(*base, "--camera", "oblique", "--exposure", 3, "--hot-air",
                "--voxel-size", 0.4) == 0
    assert not np.array_equal(front, iio.imread(run / "render" / "frame_000000.png"))
    assert _run(*base, "--camera", "10,5,-20:10,4,5", "--fov", 30) == 0


@pytest.mark.parametrize(
    "argv, message",
    [
        (["render", "{missing}"], "run folder not found"),
        (["render", "{empty}"], "no frame files"),
        (["render", "{run}", "--frames", "3-7"], "bad --frames"),
        (["render", "{run}", "--frames", "1:2:0"], "bad --frames"),
        (["render", "{run}", "--frames", "40"], "frame 40 not found"),
        (["render", "{run}", "--frames", "10:20"], "matches none"),
        (["render", "{run}", "--camera", "sideways"], "bad --camera"),
        (["render", "{run}", "--camera", "1,2"], "bad --camera position"),
        (["render", "{badscene}"], "bad [render] table"),
        (["render", "{broken}"], "cannot read frame file"),
        (["sheet", "{run}", "{missing}", "--frames", "0"], "run folder not found"),
        (["sheet", "{run}", "--frames", "50,x"], "bad --frames"),
        (["sheet", "{run}", "--frames", "7,8"], "none of the frames"),
        (["sheet", "{run}", "--frames", "0", "-o", "{missing}/s.png"],
         "output folder does not exist"),
    ],
)
def test_bad_input_gives_a_message_and_status_2(tmp_path, tiny_run, capsys, argv, message):
    paths = {
        "missing": tmp_path / "nope",
        "empty": tmp_path / "empty",
        "run": tiny_run("run", frames=2),
        "badscene": tiny_run("badscene", frames=1, render_toml="[render]\nwidht = 3\n"),
        "broken": tiny_run("broken", frames=1),
    }
    (tmp_path / "empty" / "frames").mkdir(parents=True)
    (paths["broken"] / "frames" / "frame_000000.npz").write_bytes(b"not a zip file")
    argv = [a.format(**paths) for a in argv] + ["-q"]
    assert _run(*argv) == 2
    err = capsys.readouterr().err
    assert message in err, err
    assert "Traceback" not in err


def test_bad_numbers_are_refused_by_argparse(tiny_run, capsys):
    run = tiny_run(frames=1)
    with pytest.raises(SystemExit) as exc:
        _parser().parse_args(["render", str(run), "--width", "abc"])
    assert exc.value.code == 2
    assert "--width" in capsys.readouterr().err


def test_help_texts(capsys):
    for cmd in ("render", "sheet"):
        with pytest.raises(SystemExit) as exc:
            _parser().parse_args([cmd, "--help"])
        assert exc.value.code == 0
        out = capsys.readouterr().out
        assert "--frames" in out and "example" in out


def test_sheet_command(tiny_run, tmp_path):
    a = tiny_run("open_boundary", frames=3)
    b = tiny_run("upwind", frames=2)
    out = tmp_path / "sheet.png"
    assert _run("sheet", a, b, "--frames", "0,2", "-o", out, "--tile-width", 80, "-q") == 0
    img = iio.imread(out)
    assert img.shape[0] > 2 * 45 and img.shape[1] > 2 * 80
