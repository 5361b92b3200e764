"""Does a preview predict the full run over the first seconds of Fig. 9? (issue 25, item 1).

For pairs of runs of one scene, a preview and the full resolution, over the frames with
`--after` <= t <= `--until` of each, in fig9a's coordinates and (a) region
(`fig9_crossing.in_region_a`):

- the flame front: the 90th percentile of every flame's x at the last frame (t = until);
- the flames' mean x-velocity inside the region, averaged over the frames;
- backflow: the share of the flames inside the region moving toward x- (v_x < 0), averaged;
- the visible share at the last frame: flames hotter than 700 K inside the region, over all
  the flames the scene's sources emit.

Runs may be longer than `--until` (a 10-s full run serves for its first 3 s: a run's first
seconds do not depend on its duration, frames fall where they fall).

    python studies/preview_trust.py --until 3 NAME=PREVIEW,FULL [NAME=PREVIEW,FULL ...]

prints one markdown row per pair: each figure at the preview and at full resolution, and their
ratio; a ratio within 0.85-1.15 (the issue's 15%) is marked ✓.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from fig9_crossing import FIG9A_SOURCE, VISIBLE_K, in_region_a

from kazakami.analysis.runs import read_fields, read_run

FIGURES = ("front", "v_x", "backflow", "visible")
TOLERANCE = 0.15


def measure(run_dir: Path, after: float, until: float) -> dict:
    run = read_run(run_dir, allow_unfinished=True)
    shift = FIG9A_SOURCE - np.asarray(run.explosions[0].position)
    emitted = sum(e.count for e in run.explosions)
    v_x, backflow, last = [], [], None
    for _, path in run.frames:
        f = read_fields(path, ["position", "kind", "temperature", "velocity", "time"])
        t = float(f["time"])
        if t > until + 1e-9:
            break
        flames = f["kind"] == 1
        pos = f["position"][flames].astype(np.float64) + shift
        inside = in_region_a(pos)
        vx = f["velocity"][flames][inside, 0]
        if t >= after and len(vx):
            v_x.append(float(vx.mean()))
            backflow.append(float(np.mean(vx < 0)))
        last = (t, pos, f["temperature"][flames], inside)
    if last is None or abs(last[0] - until) > 0.05:
        raise SystemExit(f"{run_dir}: no frame at t = {until} (last read: "
                         f"{last[0] if last else 'none'})")
    _, pos, temp, inside = last
    return {"front": float(np.percentile(pos[:, 0], 90)), "v_x": float(np.mean(v_x)),
            "backflow": float(np.mean(backflow)),
            "visible": np.count_nonzero(inside & (temp > VISIBLE_K)) / emitted}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("pairs", nargs="+", metavar="NAME=PREVIEW,FULL")
    ap.add_argument("--after", type=float, default=0.5, help="averages from t (0.5 s)")
    ap.add_argument("--until", type=float, default=3.0, help="the last frame's t (3 s)")
    args = ap.parse_args(argv)
    print("| run | " + " | ".join(f"{k}: preview / full (ratio)" for k in FIGURES) + " |")
    print("|---|" + "---|" * len(FIGURES))
    for pair in args.pairs:
        name, _, folders = pair.partition("=")
        preview, full = (measure(Path(p), args.after, args.until) for p in folders.split(","))
        cells = []
        for k in FIGURES:
            ratio = preview[k] / full[k] if full[k] else float("nan")
            mark = " ✓" if abs(ratio - 1) <= TOLERANCE else ""
            fmt = ".1%" if k in ("backflow", "visible") else ".2f"
            cells.append(f"{preview[k]:{fmt}} / {full[k]:{fmt}} ({ratio:.2f}{mark})")
        print(f"| {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
