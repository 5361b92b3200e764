"""write_report: the files, the table, the folder rule and the sheet frames."""

from __future__ import annotations

import numpy as np
import pytest
from analysis_helpers import translated_copy

from kazakami.analysis import AnalysisError, compare_runs, write_report
from kazakami.analysis.report import MARKER, PLOTS, sheet_frame_numbers

OWN = {"report.md", "metrics.json", "metrics.csv", *PLOTS}


@pytest.fixture(scope="module")
def result(runs):
    return compare_runs([runs["small"], runs["wide"]], after=0.1, labels=["open", "big"])


def test_report_files_and_table(result, tmp_path):
    out = tmp_path / "report"
    report = write_report(result, out, sheets=False)
    assert report == out / "report.md"
    assert {p.name for p in out.iterdir()} == OWN
    for png in PLOTS:
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = report.read_text()
    assert text.splitlines()[0] == MARKER
    assert "Reference run: **big**" in text and "largest domain volume" in text
    rows = [line for line in text.splitlines() if line.startswith(("| open", "| big"))]
    assert len(rows) == 2 and "**(ref)**" in rows[1]
    small = result.runs[0]
    assert f"| {small.counts['air_start']:,} | {small.counts['wall_start']:,} |" in rows[0]
    assert f"{small.averages['backflow']:.3f}" in rows[0]
    assert "t ≥ 0.1 s" in text and "side 1 " in text
    for png in PLOTS:
        assert f"]({png})" in text
    assert "sheet.png" not in text


def test_report_with_sheet(result, tmp_path):
    out = tmp_path / "report"
    write_report(result, out)
    assert (out / "sheet.png").stat().st_size > 1000
    text = (out / "report.md").read_text()
    assert "![contact sheet](sheet.png)" in text and "Frames 0, 1, 2, 3, 4." in text


def test_refuses_a_foreign_folder_and_replaces_its_own(result, tmp_path):
    foreign = tmp_path / "notes"
    foreign.mkdir()
    (foreign / "todo.txt").write_text("keep me")
    with pytest.raises(AnalysisError, match="notes is not empty"):
        write_report(result, foreign, sheets=False)
    assert [p.name for p in foreign.iterdir()] == ["todo.txt"]
    (foreign / "report.md").write_text("# my own report\n")
    with pytest.raises(AnalysisError, match="notes is not empty"):
        write_report(result, foreign, sheets=False)
    assert (foreign / "report.md").read_text() == "# my own report\n"

    ours = tmp_path / "ours"
    write_report(result, ours, sheets=False)
    (ours / "metrics.csv").write_text("stale")
    write_report(result, ours, sheets=False)
    assert (ours / "metrics.csv").read_text().startswith("label,path,reference")


def test_sheet_frames(result):
    assert sheet_frame_numbers(result) == [0, 1, 2, 3, 4]
    assert sheet_frame_numbers(result, "1:5:2") == [1, 3]
    with pytest.raises(AnalysisError, match="--sheet-frames"):
        sheet_frame_numbers(result, "a:b")
    with pytest.raises(AnalysisError, match="selects none"):
        sheet_frame_numbers(result, "50,60")


def test_the_region_line_and_flames_final(result, runs, tmp_path):
    text = write_report(result, tmp_path / "origin", sheets=False).read_text()
    u = result.region
    assert f"- common region: [0, {u[0]:.4g}] × [0, {u[1]:.4g}] × [0, {u[2]:.4g}];" in text
    assert "--align" not in text
    assert "| flames final (region) |" in text
    row = next(line for line in text.splitlines() if line.startswith("| open"))
    assert f"| {result.runs[0].final['n_flame']:,} |" in row

    moved = translated_copy(runs["small"], tmp_path / "moved", (1.0, 0.0, 0.5))
    aligned = compare_runs([moved, runs["wide"]], after=0.1, align="explosion")
    text = write_report(aligned, tmp_path / "aligned", sheets=False).read_text()
    lo, u = aligned.region_lower, aligned.region
    assert np.allclose(lo, [1.0, 0.0, 0.5])
    assert (f"- common region: [1, {u[0]:.4g}] × [0, {u[1]:.4g}] × [0.5, {u[2]:.4g}];"
            in text)
    assert "the coordinates of **moved**, the other runs moved by wide (1, 0, 0.5)" in text
