"""The comparison report: ``report.md`` with a summary table, plots and a contact sheet.

Files written into the report folder::

    report.md            the table, settings, warnings and embedded images (relative links)
    metrics.json         everything, per-frame series included
    metrics.csv          the summary table, one row per run
    backflow.png  flame_front.png  air_velocity.png  discrepancy.png
    sheet.png            runs (rows) x a few frames (columns), unless sheets=False

A folder is reused only when its ``report.md`` carries :data:`MARKER`, so that a mistyped
``-o`` never overwrites unrelated files.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure

from ..io.errors import RunFolderError
from ..io.frame_selection import parse_frames, select_frames
from .compare import Comparison, write_csv, write_json
from .errors import AnalysisError

MARKER = "<!-- written by kazakami compare -->"
PLOTS = ("backflow.png", "flame_front.png", "air_velocity.png", "discrepancy.png")
SHEET = "sheet.png"
OWN_FILES = ("report.md", "metrics.json", "metrics.csv", *PLOTS, SHEET)
SHEET_COLUMNS = 5
_TAB20 = colormaps["tab20"]
TILE_SIZE = (240, 135)  # small tiles: the sheet is rendered on the fly when PNGs are missing


def check_report_dir(out_dir) -> Path:
    """Raise unless ``out_dir`` is missing, empty, or an earlier compare report."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise AnalysisError(f"report folder {out} exists and is not a folder")
    if out.is_dir() and any(out.iterdir()):
        report = out / "report.md"
        first_line = ""
        if report.is_file():
            with open(report, errors="replace") as f:
                first_line = f.readline().strip()
        if first_line != MARKER:
            raise AnalysisError(f"report folder {out} is not empty and holds no report written "
                                "by 'kazakami compare'; choose another -o folder")
    return out


# ----------------------------------------------------------------------------- plots
def _plot(path: Path, result: Comparison, title: str, ylabel: str, curves) -> Path:
    """One line per run: ``curves(run)`` -> list of (values, label suffix, line style)."""
    many = len(result.runs) > 8  # then a wider figure with the legend beside it, 20 colours
    fig = Figure(figsize=(9.5 if many else 7.0, 4.2 if many else 3.6), dpi=110,
                 layout="constrained")
    ax = fig.subplots()
    cycle = 20 if many else 10
    colors = [(f"C{i % 10}" if not many else _TAB20(i % cycle)) for i in range(len(result.runs))]
    for run, color in zip(result.runs, colors):
        label = run.label + (" (reference)" if run.is_reference else "")
        for values, suffix, style in curves(run):
            ax.plot(run.series.time, values, style, color=color, label=label + suffix,
                    lw=2.2 if run.is_reference else 1.4)
    ax.axvline(result.after, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    if many:
        ax.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(1.01, 1.0), ncol=1)
    else:
        ax.legend(fontsize=7, loc="best")
    fig.savefig(path)
    return path


def write_plots(result: Comparison, out_dir: Path) -> list[Path]:
    """The four time-series plots (the dotted line marks ``after``)."""
    out_dir = Path(out_dir)
    return [
        _plot(out_dir / "backflow.png", result, "backflow: share of flames moving against d",
              "backflow index", lambda r: [(r.series.backflow, "", "-")]),
        _plot(out_dir / "flame_front.png", result, "flame front along d (solid mean, dashed p90)",
              "position . d", lambda r: [(r.series.front_mean, " mean", "-"),
                                         (r.series.front_p90, " p90", "--")]),
        _plot(out_dir / "air_velocity.png", result, "mean air velocity along d (drift)",
              "u . d", lambda r: [(r.series.air_along, "", "-")]),
        _plot(out_dir / "discrepancy.png", result,
              f"discrepancy from {result.reference_run.label}", "D",
              lambda r: [(r.series.discrepancy, "", "-")]),
    ]


# ----------------------------------------------------------------------------- sheet
def sheet_frame_numbers(result: Comparison, spec: str | None = None) -> list[int]:
    """Frames of the contact sheet: ``spec`` (``--frames`` syntax) picked among the frames
    of any run, or by default ~5 evenly spaced frames that all runs have."""
    have = [{int(n) for n in r.series.frame} for r in result.runs]
    union = sorted(set().union(*have))
    if spec is not None:
        try:
            numbers = select_frames(parse_frames(spec), union, require_listed=False)
        except RunFolderError as exc:
            raise AnalysisError(str(exc).replace("--frames", "--sheet-frames")) from None
        if not set(numbers) & set(union):
            raise AnalysisError(f"--sheet-frames {spec!r} selects none of the runs' frames")
        return numbers
    shared = sorted(set.intersection(*have)) or union
    picks = np.unique(np.round(np.linspace(0, len(shared) - 1, SHEET_COLUMNS)).astype(int))
    return [shared[i] for i in picks]


def write_sheet(result: Comparison, out_dir: Path, frames: list[int],
                progress: bool = False) -> Path:
    from ..render.sheet import contact_sheet  # lazy: the renderer loads only for a sheet

    labels = [r.label + (" (ref)" if r.is_reference else "") for r in result.runs]
    return contact_sheet([r.path for r in result.runs], frames, output=Path(out_dir) / SHEET,
                         width=TILE_SIZE[0], height=TILE_SIZE[1], labels=labels,
                         progress=progress and sys.stderr.isatty())


# ----------------------------------------------------------------------------- markdown
def _num(value, spec: str = ".3g") -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    return format(value, spec)


def _vector(v) -> str:
    return "(" + ", ".join(f"{x:.3g}" for x in v) + ")"


TABLE = (
    ("run", lambda r: r.label + (" **(ref)**" if r.is_reference else "")),
    ("domain", lambda r: " × ".join(f"{v:.3g}" for v in r.domain_size)),
    ("air start", lambda r: f"{r.counts['air_start']:,}"),
    ("wall start", lambda r: f"{r.counts['wall_start']:,}"),
    ("flames end", lambda r: f"{r.counts['flame_end']:,}"),
    ("flames final (region)", lambda r: f"{r.final['n_flame']:,}"),
    ("steps", lambda r: _num(r.steps, ",")),
    ("wall time (s)", lambda r: _num(r.wall_time, ".1f")),
    ("s/step", lambda r: _num(r.seconds_per_step, ".3g")),
    ("backflow avg", lambda r: _num(r.averages["backflow"], ".3f")),
    ("front mean avg / final", lambda r: f"{_num(r.averages['front_mean'])} / "
                                         f"{_num(r.final['front_mean'])}"),
    ("front p90 avg / final", lambda r: f"{_num(r.averages['front_p90'])} / "
                                        f"{_num(r.final['front_p90'])}"),
    ("air u·d avg", lambda r: _num(r.averages["air_along"])),
    ("air \\|u\\| avg", lambda r: _num(r.averages["air_speed"])),
    ("discrepancy avg", lambda r: _num(r.averages["discrepancy"], ".3f")),
)


def _region(result: Comparison) -> str:
    """[a, b] × [c, d] × [e, f]; the near corner is printed only when it is not the origin."""
    lower, upper = result.region_lower, result.region
    if not np.any(lower != 0):
        return " × ".join(f"[0, {b:.4g}]" for b in upper)
    return " × ".join(f"[{a:.4g}, {b:.4g}]" for a, b in zip(lower, upper))


def _alignment(result: Comparison) -> list[str]:
    """The settings line of ``--align explosion`` (none for the default, origin)."""
    if result.align == "origin":
        return []
    first = result.runs[0]
    shifts = ", ".join(f"{r.label} {_vector(r.shift)}" for r in result.runs[1:]) or "none"
    return [f"- boxes aligned on the first explosions (`--align {result.align}`): positions in "
            f"the coordinates of **{first.label}**, the other runs moved by {shifts}"]


def render_markdown(result: Comparison, sheet: Path | None, sheet_frames: list[int],
                    notes: list[str]) -> str:
    ref = result.reference_run
    directions = {tuple(np.round(r.direction, 6)) for r in result.runs}
    if result.direction is not None:
        direction = f"{result.direction} (--direction) = {_vector(ref.direction)}"
    elif len(directions) == 1:
        direction = f"{_vector(ref.direction)}, from the explosions (sum of count × velocity)"
    else:
        direction = "from each run's explosions: " + ", ".join(
            f"{r.label} {_vector(r.direction)}" for r in result.runs)
    lines = [
        MARKER,
        "# Run comparison",
        "",
        f"Reference run: **{ref.label}** (`{ref.path}`), chosen by {result.reference_rule}.",
        "",
        "## Settings",
        "",
        f"- time averages over frames with t ≥ {result.after:g} s (`--after`)",
        f"- discrepancy voxels: cubes of side {result.voxel:g} (`--voxel`)",
        f"- direction d: {direction}",
        *_alignment(result),
        (f"- common region: {_region(result)}; "
         "only particles inside it count in the metrics (counts and cost are whole runs)"),
        "",
        "## Summary",
        "",
        "| " + " | ".join(name for name, _ in TABLE) + " |",
        "|" + "|".join("---" for _ in TABLE) + "|",
    ]
    lines += ["| " + " | ".join(cell(r) for _, cell in TABLE) + " |" for r in result.runs]
    lines += [
        "",
        ("Backflow: share of flames with v·d < 0 (a stalled cloud scores ~0.5 from noise "
         "alone, so read it with the flame front). Front: flame positions along d, mean and "
         "90th percentile. Flames final: flames inside the common region at the last frame "
         "(flames end counts the whole box). Air u: mean velocity of the (non-pending) air; "
         "a drifting atmosphere is an artefact. Discrepancy: Σ|F − F_ref| / (Σ|F| + Σ|F_ref|) "
         "of the voxelised flame temperature excess, 0 identical, 1 disjoint."),
        "",
    ]
    if result.warnings or notes:
        lines += ["## Warnings", ""] + [f"- {w}" for w in [*result.warnings, *notes]] + [""]
    lines += ["## Plots", ""]
    lines += [f"![{Path(p).stem}]({p})" for p in PLOTS]
    lines += [""]
    if sheet is not None:
        lines += ["## Contact sheet", "", f"Frames {', '.join(map(str, sheet_frames))}.", "",
                  f"![contact sheet]({SHEET})", ""]
    return "\n".join(lines)


def write_report(result: Comparison, out_dir, sheets: bool = True, *,
                 sheet_frames: str | None = None, progress: bool = False) -> Path:
    """Write the report folder for ``result``; returns the path of ``report.md``.

    ``sheet_frames`` picks the contact sheet's columns (``--frames`` syntax); by default
    ~5 evenly spaced frames all runs have. Raises :class:`AnalysisError` before writing
    anything when the folder holds other files or ``sheet_frames`` is bad.
    """
    out = check_report_dir(out_dir)
    frames = sheet_frame_numbers(result, sheet_frames) if sheets else []
    out.mkdir(parents=True, exist_ok=True)
    report = out / "report.md"
    # marked as ours first, so a run that fails half-way can be repeated into the same folder
    report.write_text(MARKER + "\n")
    write_plots(result, out)
    write_json(result, out / "metrics.json")
    write_csv(result, out / "metrics.csv")
    notes, sheet = [], None
    if sheets:

        try:
            sheet = write_sheet(result, out, frames, progress=progress)
        except (RunFolderError, OSError, ValueError) as exc:  # keep the metrics all the same
            notes.append(f"contact sheet failed: {type(exc).__name__}: {exc}")
    if sheet is None:
        (out / SHEET).unlink(missing_ok=True)  # a stale sheet of an earlier report
    report.write_text(render_markdown(result, sheet, frames, notes) + "\n")
    return report
