"""The air drift of `kazakami compare`, and the same over the air away from the flames only.

Issue 13 asks for the mean air velocity *away from the flames* within 0.2 of the reference's.
`kazakami compare` averages over all the air in the common region, which includes the air the
explosion itself moves. This script gives both, per run, time-averaged over t >= 0.5 s: the
mean velocity along +x of the non-pending air in the first run's box, and of the air in unit
voxels with no flame within k voxels (k = 0, 1, 2, 4). Runs are laid over the first one at
their first explosion (as `--align explosion`).

    python studies/drift_away_from_flames.py runs/fig9a runs/fig9d runs/fig9-far

Backs docs/upwind.md, "How the default measures" (the drift of domain (d)).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from scipy.ndimage import binary_dilation
from study_plan import harness

from kazakami.analysis.runs import Run, read_run
from kazakami.io.frames import has_air, read_frame

DILATIONS = (0, 1, 2, 4)


def explosion_at(run: Run) -> np.ndarray:
    return np.asarray(run.explosions[0].position, np.float64)


def drifts(run: Run, box, origin_explosion, after: float = 0.5) -> dict[str, float]:
    """Time-averaged air velocity along x: all the air, and the air k voxels clear of flames."""
    shift = origin_explosion - explosion_at(run)
    shape = np.ceil(np.asarray(box) - 1e-9).astype(int)
    series = {"all": [], **{f"clear of flames by {k}": [] for k in DILATIONS}}
    for _, path in run.frames:
        frame = read_frame(path)
        if not has_air(frame) or float(frame["time"]) < after - 1e-9:
            continue
        pos = frame["position"] + shift
        inside = np.all((pos >= 0) & (pos <= box), axis=1)
        air = (frame["kind"] == 0) & ~frame["pending"] & inside
        flame = (frame["kind"] == 1) & inside
        cell = np.minimum(np.floor(pos).astype(int), shape - 1)
        occupied = np.zeros(shape, bool)
        occupied[tuple(cell[flame].T)] = True
        u = frame["velocity"][air, 0].astype(np.float64)
        series["all"].append(u.mean())
        for k in DILATIONS:
            near = binary_dilation(occupied, iterations=k) if k else occupied
            clear = ~near[tuple(cell[air].T)]
            series[f"clear of flames by {k}"].append(u[clear].mean() if clear.any() else np.nan)
    return {name: float(np.nanmean(v)) for name, v in series.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path,
                    help="finished run folders; the first sets the box")
    args = ap.parse_args(argv)
    machine = harness.print_header("drift_away_from_flames " + " ".join(map(str, args.runs)))
    runs = [read_run(path) for path in args.runs]
    box, origin = runs[0].domain_size, explosion_at(runs[0])
    print("| run | all the air | " + " | ".join(f"no flame within {k} voxels" for k in DILATIONS)
          + " |")
    print("|---|" + "---:|" * (1 + len(DILATIONS)))
    for path, run in zip(args.runs, runs):
        d = drifts(run, box, origin)
        print(f"| {path} | " + " | ".join(f"{v:+.3f}" for v in d.values()) + " |")
    harness.print_footer(machine)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
