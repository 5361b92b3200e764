"""``kazakami compare``: the main CLI calls :func:`register` with its subparsers object.

Bad input (missing folder, no frames, unfinished run, different fps, unknown reference,
a report folder holding other files) prints one ``kazakami: error: ...`` line naming the
folder or flag and returns 2, with nothing written.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

BAD_INPUT = 2
ALIGNS = ("origin", "explosion")  # compare.ALIGNS; not imported, so that --help stays fast

DESCRIPTION = """\
Compare finished runs of the same fps over the region all their domains share
(the intersection of the boxes [0, L]; with --align explosion, of the boxes
moved so that the runs' first explosions coincide): backflow of the flames
against the explosion direction d, the flame front along d, the mean air
velocity (drift), the flames left in the region, and the discrepancy of the
voxelised flame temperature excess from a reference run (default: the largest
domain). Writes REPORT_DIR/report.md with a table, plots and a contact sheet,
plus metrics.json and metrics.csv.
"""

EPILOG = """\
examples:
  kazakami compare runs/fig9a runs/fig9b runs/fig9c runs/fig9d -o compare/fig9
  kazakami compare runs/open runs/upwind --labels open,upwind --after 1 --no-sheets
  kazakami compare runs/a runs/b --reference runs/b --direction x+ --voxel 0.5
  kazakami compare runs/small runs/far-boundary --align explosion
"""


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"{text} must be a positive length")
    return value


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text} is not a number of seconds")
    return value


def run_compare(args) -> int:
    # imported here, for the CLI's start-up time (a command loads only what it runs)
    from .compare import compare_runs
    from .errors import AnalysisError
    from .report import check_report_dir, write_report

    labels = [s.strip() for s in args.labels.split(",")] if args.labels else None
    try:
        check_report_dir(args.output)  # before the (long) reading, and before writing
        result = compare_runs(args.runs, reference=args.reference, after=args.after,
                              voxel=args.voxel, direction=args.direction, labels=labels,
                              allow_unfinished=args.allow_unfinished,
                              progress=not args.quiet, align=args.align)
        report = write_report(result, args.output, sheets=not args.no_sheets,
                              sheet_frames=args.sheet_frames, progress=not args.quiet)
    except AnalysisError as exc:
        print(f"kazakami: error: {exc}", file=sys.stderr)
        return BAD_INPUT
    for warning in result.warnings:
        print(f"kazakami: warning: {warning}", file=sys.stderr)
    if not args.quiet:
        print(f"reference {result.reference_run.label}; wrote {report}")
    return 0


def register(subparsers) -> None:
    """Add the ``compare`` subcommand to an argparse subparsers object."""
    p = subparsers.add_parser(
        "compare", help="compare runs: backflow, flame front, drift, discrepancy",
        description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("runs", nargs="+", metavar="RUN", help="run folders written by 'kazakami run'")
    p.add_argument("-o", "--output", type=Path, default=Path("compare"), metavar="REPORT_DIR",
                   help="report folder (default ./compare; an earlier report there is replaced)")
    p.add_argument("--reference", metavar="RUN",
                   help="reference run, as its folder or label (default: the largest domain)")
    p.add_argument("--after", type=_seconds, default=0.5, metavar="T",
                   help="time averages over frames with t >= T seconds (default 0.5)")
    p.add_argument("--voxel", type=_positive_float, default=1.0, metavar="H",
                   help="voxel side of the discrepancy field (default 1.0)")
    p.add_argument("--direction", metavar="D",
                   help="x+, x-, y+, y-, z+ or z-: the explosion direction d (default: the "
                        "sum of count x velocity of the explosions, +y when zero)")
    p.add_argument("--align", choices=ALIGNS, default="origin",
                   help="how the boxes are laid over each other: 'origin' (default) puts every "
                        "box at [0, L]; 'explosion' moves each run so that its first "
                        "[[explosion]] sits on the first listed run's, for a larger reference "
                        "domain around the same source (positions, the common region and the "
                        "flame front are then in the first run's coordinates)")
    p.add_argument("--labels", metavar="A,B,...", help="run names in the report (default: "
                   "folder names)")
    p.add_argument("--no-sheets", action="store_true", help="no contact sheet")
    p.add_argument("--sheet-frames", metavar="SPEC",
                   help="contact sheet frames, e.g. 0:301:60 or 30,90,150 (default: ~5 evenly "
                        "spaced frames all runs have)")
    p.add_argument("--allow-unfinished", action="store_true",
                   help="accept runs without summary.json or that were interrupted")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=run_compare)
