"""compare_runs: per-frame measures, common region, reference, discrepancy, dumps."""

from __future__ import annotations

import csv
import json
from itertools import pairwise

import numpy as np
import pytest
from analysis_helpers import shifted_copy

from kazakami.analysis import AnalysisError, compare_runs
from kazakami.analysis.compare import measure_frame, write_csv, write_json

UPPER = np.array([4.0, 4.0, 4.0])
Y = np.array([0.0, 1.0, 0.0])


def constructed_frame():
    """Flames and air inside the 4-box, plus decoys outside it, pending air and walls."""
    rows = [  # kind, pending, position, velocity, temperature
        (1, False, (1, 1, 1), (0, -1, 0), 1288.0),  # inside, backward
        (1, False, (1, 3, 1), (0, 2, 0), 788.0),  # inside, forward
        (1, False, (1, 2, 1), (0, -3, 0), 388.0),  # inside, backward
        (1, False, (6, 1, 1), (0, 5, 0), 5288.0),  # outside the common region
        (0, False, (2, 2, 2), (1, 0, 0), 288.0),  # air
        (0, False, (3, 2, 2), (1, 2, 0), 288.0),  # air
        (0, True, (2, 2, 2), (100, 100, 100), 288.0),  # pending inflow
        (2, False, (2, 0.1, 2), (-50, 0, 0), 288.0),  # wall
        (0, False, (2, 2, 7), (999, 0, 0), 288.0),  # air outside
    ]
    kind, pending, position, velocity, temperature = zip(*rows)
    return {
        "kind": np.array(kind, np.uint8), "pending": np.array(pending),
        "position": np.array(position, np.float32), "velocity": np.array(velocity, np.float32),
        "temperature": np.array(temperature, np.float32), "time": np.float64(0.7),
    }


def test_measure_frame_ignores_outside_pending_and_walls():
    meas = measure_frame(constructed_frame(), UPPER, Y, 288.0, 1.0)
    assert meas.time == pytest.approx(0.7)
    assert meas.backflow == pytest.approx(2 / 3)
    assert meas.front_mean == pytest.approx(2.0)
    assert meas.front_p90 == pytest.approx(np.percentile([1.0, 3.0, 2.0], 90))
    assert np.allclose(meas.air_velocity, [1.0, 1.0, 0.0])
    assert (meas.n_flame, meas.n_air) == (3, 2)
    # whole-box counts include what the region leaves out
    assert meas.counts == {"n_air": 3, "n_flame": 4, "n_wall": 1, "n_pending": 1}
    assert meas.field.sum() == pytest.approx(1000.0 + 500.0 + 100.0)
    assert meas.field.max() == pytest.approx(1000.0)


def test_compare_two_runs(runs):
    result = compare_runs([runs["small"], runs["wide"]], after=0.1)
    small, wide = result.runs
    assert result.reference == 1 and wide.is_reference and not small.is_reference
    assert result.reference_rule == "largest domain volume"
    assert np.allclose(result.region, np.minimum(small.domain_size, wide.domain_size))
    assert result.region[0] < 4.5 < wide.domain_size[0]
    assert np.array_equal(wide.direction, Y)
    summary = json.loads((runs["small"] / "summary.json").read_text())
    assert small.counts["air_start"] == summary["n_air_init"]
    assert small.counts["wall_start"] == summary["n_wall"]
    assert small.counts["flame_end"] == summary["n_flame"] == 100
    assert small.counts["air_end"] == summary["n_air"]
    assert small.steps == summary["steps"]
    assert small.seconds_per_step == pytest.approx(summary["wall_time"] / summary["steps"])
    assert wide.counts["air_start"] > 1.8 * small.counts["air_start"]
    s = small.series
    assert s.frame.tolist() == [0, 1, 2, 3, 4]
    assert np.isnan(s.backflow[0]) and np.all(np.isfinite(s.backflow[1:]))
    assert np.all((s.backflow[1:] >= 0) & (s.backflow[1:] <= 1))
    assert np.all(s.front_p90[1:] > s.front_mean[1:])
    assert small.averages["backflow"] == pytest.approx(np.mean(s.backflow[1:]))
    assert small.final["front_mean"] == s.front_mean[-1]
    assert np.array_equal(wide.series.discrepancy, np.zeros(5))
    assert 0 <= small.averages["discrepancy"] < 0.5  # same blast, only the boxes differ
    assert result.warnings == []


def test_run_against_itself_and_shifted_copies(runs, tmp_path):
    wide = runs["wide"]
    same = compare_runs([wide, wide], after=0.1, labels=["a", "b"])
    assert [r.averages["discrepancy"] for r in same.runs] == [0.0, 0.0]
    shifts = (0.5, 1.0, 2.0, 4.0)
    copies = [shifted_copy(wide, tmp_path / f"shift-{s:g}", s) for s in shifts]
    result = compare_runs([wide, *copies], reference=wide, after=0.1)
    values = [r.averages["discrepancy"] for r in result.runs[1:]]
    assert result.reference == 0
    assert all(a < b for a, b in pairwise(values)), values
    assert values[0] > 0.05
    # the flame front along y is blind to a shift along x
    assert result.runs[1].averages["front_mean"] == pytest.approx(
        result.runs[0].averages["front_mean"], abs=1e-5)


def test_direction_override_and_reference_by_label(runs):
    result = compare_runs([runs["small"], runs["wide"]], reference="small", direction="y-",
                          after=0.1)
    assert result.reference == 0 and result.reference_rule == "--reference"
    up = compare_runs([runs["small"]], after=0.1).runs[0]
    down = result.runs[0]
    assert np.array_equal(down.direction, [0.0, -1.0, 0.0])
    assert down.averages["front_mean"] == pytest.approx(-up.averages["front_mean"])
    assert down.averages["backflow"] == pytest.approx(1 - up.averages["backflow"], abs=0.05)


def test_bad_input_raises_naming_the_folder_or_flag(runs, run_copy):
    with pytest.raises(AnalysisError, match="--reference elsewhere: not one of"):
        compare_runs([runs["small"], runs["wide"]], reference="elsewhere")
    fast = run_copy("small", "fast")
    scene = (fast / "scene.toml").read_text().replace("fps = 10.0", "fps = 20.0")
    (fast / "scene.toml").write_text(scene)
    with pytest.raises(AnalysisError, match=r"different fps: .*small at 10, .*fast at 20"):
        compare_runs([runs["small"], fast])
    with pytest.raises(AnalysisError, match="--direction"):
        compare_runs([runs["small"]], direction="up")
    with pytest.raises(AnalysisError, match="--voxel"):
        compare_runs([runs["small"]], voxel=0)
    with pytest.raises(AnalysisError, match="2 labels for 1 runs"):
        compare_runs([runs["small"]], labels=["a", "b"])


def test_warning_when_no_frame_is_late_enough(runs):
    result = compare_runs([runs["small"]], after=5.0)
    assert np.isnan(result.runs[0].averages["backflow"])
    assert any("no frame at t >= 5 s" in w for w in result.warnings)


def test_json_and_csv_dumps(runs, tmp_path):
    result = compare_runs([runs["small"], runs["wide"]], after=0.1)
    data = json.loads(write_json(result, tmp_path / "m.json").read_text())
    assert data["reference"] == "wide"
    assert data["settings"]["after"] == 0.1 and data["settings"]["direction"] == "explosions"
    series = data["runs"][0]["series"]
    assert series["backflow"][0] is None  # nan -> null
    assert series["backflow"][1:] == pytest.approx(result.runs[0].series.backflow[1:].tolist())
    assert len(series["air_velocity"]) == 5 and len(series["air_velocity"][0]) == 3
    with open(write_csv(result, tmp_path / "m.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["label"] for r in rows] == ["small", "wide"]
    assert [r["reference"] for r in rows] == ["False", "True"]
    assert float(rows[0]["backflow_avg"]) == pytest.approx(result.runs[0].averages["backflow"])
