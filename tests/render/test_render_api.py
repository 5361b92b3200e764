"""The Python API: render_run, contact_sheet, frame selection."""

from __future__ import annotations

import imageio.v2 as imageio
import imageio.v3 as iio
import numpy as np
import pytest

from kazakami.io.frame_selection import parse_frames, select_frames
from kazakami.render import (
    RenderError,
    RenderSettings,
    contact_sheet,
    list_frames,
    read_run,
    render_run,
)


def test_render_run_returns_the_pngs_and_writes_the_movie(tiny_run):
    run = tiny_run(frames=3, fps=12)
    paths = render_run(run, width=80, height=48, progress=False)
    assert paths == [run / "render" / f"frame_{i:06d}.png" for i in range(3)]
    assert all(iio.imread(p).shape == (48, 80, 3) for p in paths)
    reader = imageio.get_reader(str(run / "movie.mp4"))
    try:
        assert reader.get_meta_data()["fps"] == pytest.approx(12)
        assert sum(1 for _ in reader) == 3
    finally:
        reader.close()


def test_render_run_with_settings_and_frame_list(tiny_run):
    run = tiny_run(frames=4)
    st = RenderSettings(width=50, height=30)  # odd width: the movie pads it
    paths = render_run(run, settings=st, frames=[3, 1], progress=False)
    assert [p.name for p in paths] == ["frame_000001.png", "frame_000003.png"]
    assert iio.imread(paths[0]).shape == (30, 50, 3)
    assert (run / "movie.mp4").stat().st_size > 0


def test_skip_existing_keeps_fresh_pngs(tiny_run):
    run = tiny_run(frames=2)
    first = render_run(run, width=40, height=24, movie=False, progress=False)
    stamp = [p.stat().st_mtime_ns for p in first]
    again = render_run(run, width=40, height=24, movie=False, progress=False, skip_existing=True)
    assert [p.stat().st_mtime_ns for p in again] == stamp


def test_read_run_and_list_frames(tiny_run, tmp_path):
    run = tiny_run("named", frames=2, fps=24)
    info = read_run(run)
    assert info.name == "named" and info.fps == 24
    assert list(list_frames(run)) == [0, 1]
    bare = tmp_path / "bare"
    (bare / "frames").mkdir(parents=True)
    info = read_run(bare)  # no scene.toml: defaults
    assert info.name == "bare" and info.fps == 30 and info.settings == RenderSettings()
    with pytest.raises(RenderError, match="no frame files"):
        render_run(bare, progress=False)


def test_contact_sheet(tiny_run, tmp_path):
    runs = [tiny_run("a", frames=3), tiny_run("b", frames=1)]
    render_run(runs[0], width=64, height=36, movie=False, progress=False)  # reused as tiles
    out = contact_sheet(runs, [0, 2], tmp_path / "s.png", width=64, progress=False)
    img = iio.imread(out)
    assert img.ndim == 3 and img.shape[2] == 3
    assert img.shape[1] >= 2 * 64 and img.shape[0] >= 2 * 36
    # Run b lacks frame 2: its tile is the light grey placeholder.
    grey = np.all(img == 200, axis=2)
    assert grey.sum() > 0.5 * 64 * 36
    # Labels changed -> different picture.
    out2 = contact_sheet(runs, "0,2", tmp_path / "s2.png", width=64, labels=["first", "second"],
                         progress=False)
    assert not np.array_equal(iio.imread(out2), img)


def test_frame_specs():
    assert parse_frames("0:10,15, 20:40:5") == [(0, 10, 1), 15, (20, 40, 5)]
    assert select_frames(parse_frames("2:8:3,9"), range(12)) == [2, 5, 9]
    assert select_frames(parse_frames(":3"), [0, 1, 2, 3]) == [0, 1, 2]
    assert select_frames(parse_frames("10:"), [5, 10, 20]) == [10, 20]
    assert select_frames(parse_frames("50"), [0, 1], require_listed=False) == [50]
    for bad in ["", "a", "1:2:3:4", "-1", "5:2:-1", "1,,2"]:
        with pytest.raises(RenderError):
            parse_frames(bad)
