"""compare_runs(align="explosion"): each run moved so that its first explosion sits on the
first listed run's, the common region being the intersection of the moved boxes."""

from __future__ import annotations

import numpy as np
import pytest
from analysis_helpers import edit_scene, gridded_copy, reboxed_copy, translated_copy

from kazakami.analysis import AnalysisError, compare_runs

MOVE = np.array([1.0, 1.0, 0.5])  # whole multiples of the grid step: moving is exact
SAME_SERIES = ("backflow", "front_mean", "front_p90", "air_along", "air_speed", "n_flame",
               "n_air")


@pytest.fixture(scope="module")
def pair(runs, tmp_path_factory):
    """(run, the same run with every particle and its explosion moved by MOVE in a box
    grown by MOVE); positions on a grid so that moving them back gives the same floats."""
    base = tmp_path_factory.mktemp("align")
    run = gridded_copy(runs["small"], base / "run")
    return run, translated_copy(run, base / "moved", MOVE)


def test_a_moved_run_aligned_on_its_explosion_measures_the_same(pair):
    run, moved = pair
    result = compare_runs([run, moved], reference=run, after=0.1, align="explosion")
    a, b = result.runs
    assert result.align == "explosion"
    assert np.array_equal(a.shift, [0.0, 0.0, 0.0]) and np.array_equal(b.shift, -MOVE)
    assert np.array_equal(result.region_lower, [0.0, 0.0, 0.0])
    assert np.allclose(result.region, a.domain_size)
    assert np.array_equal(b.series.discrepancy, np.zeros(5))
    for name in SAME_SERIES:
        assert np.array_equal(getattr(b.series, name), getattr(a.series, name),
                              equal_nan=True), name
    assert b.final["n_flame"] == a.final["n_flame"] > 50
    rows = result.summary_rows()
    assert rows[0]["flames_final"] == rows[1]["flames_final"] == a.final["n_flame"]
    assert rows[1]["backflow_avg"] == rows[0]["backflow_avg"]
    assert rows[1]["front_p90_final"] == rows[0]["front_p90_final"]


def test_at_the_origin_the_moved_run_differs(pair):
    run, moved = pair
    result = compare_runs([run, moved], reference=run, after=0.1)  # align="origin"
    a, b = result.runs
    assert result.align == "origin" and np.array_equal(b.shift, [0.0, 0.0, 0.0])
    assert b.averages["discrepancy"] > 0.3
    # flames past x = L leave the region; those left are higher by MOVE . d = 1
    assert b.final["n_flame"] < a.final["n_flame"]
    assert b.counts["flame_end"] == a.counts["flame_end"]  # the whole box still holds them
    assert result.summary_rows()[1]["flames_final"] == b.final["n_flame"]
    assert b.averages["front_mean"] > a.averages["front_mean"] + 0.5


def test_listed_first_the_moved_run_gives_the_coordinates(pair):
    run, moved = pair
    result = compare_runs([moved, run], reference=run, after=0.1, align="explosion")
    b, a = result.runs
    size = a.domain_size
    assert np.array_equal(a.shift, MOVE) and np.array_equal(b.shift, [0.0, 0.0, 0.0])
    # [0, L + MOVE] and the run's box moved to [MOVE, MOVE + L]
    assert np.allclose(result.region_lower, MOVE)
    assert np.allclose(result.region, size + MOVE)
    assert np.array_equal(a.series.discrepancy, np.zeros(5))
    # the front is p . d in the moved run's coordinates: d = +y, MOVE_y = 1
    assert a.averages["front_mean"] == pytest.approx(b.averages["front_mean"], abs=1e-9)
    alone = compare_runs([run], after=0.1).runs[0]
    assert a.averages["front_mean"] == pytest.approx(alone.averages["front_mean"] + 1.0)
    assert a.final["front_p90"] == pytest.approx(alone.final["front_p90"] + 1.0)
    assert a.final["n_flame"] == b.final["n_flame"]


def test_the_common_region_is_the_intersection_of_the_moved_boxes(runs, tmp_path):
    # a small box, a far-boundary reference around the same source, and a narrower third
    small = reboxed_copy(runs["small"], tmp_path / "small", (49.8, 19.9, 19.9), (8, 3, 9.95))
    large = reboxed_copy(runs["small"], tmp_path / "large", (100, 40, 40), (20, 3, 20))
    third = reboxed_copy(runs["small"], tmp_path / "third", (30, 10, 10), (5, 3, 5))

    two = compare_runs([small, large], after=0.1, align="explosion")
    assert np.allclose(two.runs[1].shift, [-12.0, 0.0, -10.05])  # (8, 3, 9.95) - (20, 3, 20)
    # large moved to [-12, 88] x [0, 40] x [-10.05, 29.95] covers the small box
    assert np.allclose(two.region_lower, [0.0, 0.0, 0.0])
    assert np.allclose(two.region, [49.8, 19.9, 19.9])

    swapped = compare_runs([large, small], after=0.1, align="explosion")
    # small moved by (12, 0, 10.05) to [12, 61.8] x [0, 19.9] x [10.05, 29.95]
    assert np.allclose(swapped.region_lower, [12.0, 0.0, 10.05])
    assert np.allclose(swapped.region, [61.8, 19.9, 29.95])

    three = compare_runs([small, large, third], after=0.1, align="explosion")
    # third moved by (3, 0, 4.95) to [3, 33] x [0, 10] x [4.95, 14.95]
    assert np.allclose(three.runs[2].shift, [3.0, 0.0, 4.95])
    assert np.allclose(three.region_lower, [3.0, 0.0, 4.95])
    assert np.allclose(three.region, [33.0, 10.0, 14.95])
    settings = three.to_dict()["settings"]
    assert settings["align"] == "explosion"
    assert settings["common_region_lower"] == pytest.approx([3.0, 0.0, 4.95])
    assert settings["common_region"] == pytest.approx([33.0, 10.0, 14.95])

    at_origin = compare_runs([small, large, third], after=0.1)
    assert np.array_equal(at_origin.region_lower, [0.0, 0.0, 0.0])
    assert np.allclose(at_origin.region, [30.0, 10.0, 10.0])


def test_a_run_without_an_explosion_cannot_be_aligned(runs, run_copy):
    bare = run_copy("small", "no-blast")
    edit_scene(bare, lambda doc: doc.pop("explosion"))
    with pytest.raises(AnalysisError, match=r"run .*no-blast has no \[\[explosion\]\]"):
        compare_runs([runs["small"], bare], align="explosion")
    with pytest.raises(AnalysisError, match=r"run .*no-blast has no \[\[explosion\]\]"):
        compare_runs([bare, runs["small"]], align="explosion")
    # at the origin it is compared as before, d = +y
    at_origin = compare_runs([runs["small"], bare], after=0.1).runs[1]
    assert np.array_equal(at_origin.direction, [0.0, 1.0, 0.0])


def test_a_bad_align_is_refused():
    with pytest.raises(AnalysisError, match="--align must be one of origin, explosion"):
        compare_runs(["anywhere"], align="centre")
