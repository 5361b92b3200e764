"""A run whose frames hold the air only every 2nd frame ([output] air_every = 2) still renders
every frame, and `compare` measures it: air metrics only where the air is."""

from __future__ import annotations

import json

import numpy as np

from kazakami.analysis import compare_runs
from kazakami.io.frames import list_frames, read_frame
from kazakami.render import render_run


def test_compare_measures_flames_everywhere_and_air_where_it_is(run_dir):
    result = compare_runs([run_dir])
    run = result.runs[0]
    flags = [bool(read_frame(p)["flames_only"]) for p in list_frames(run_dir)]
    assert flags == [False, True, False, True, False]
    air = np.isfinite(run.series.air_along)
    np.testing.assert_array_equal(air, ~np.array(flags))
    np.testing.assert_array_equal(np.isfinite(run.series.n_air), ~np.array(flags))
    assert np.isfinite(run.series.front_mean[1:]).all()  # flames in every frame after 0
    summary = json.loads((run_dir / "summary.json").read_text())
    assert run.counts["air_end"] == summary["n_air"]
    assert run.counts["pending_end"] == summary["n_pending"]


def test_every_frame_renders(run_dir):
    pngs = render_run(run_dir, width=32, height=18, movie=False, progress=False)
    assert len(pngs) == len(list_frames(run_dir))
