"""Which faces the flames leave through, and how much of the visible flame moves backward
(issue 25 item 5: the paper's words on Fig. 10 and 11, "no visible backflow; the flames
mostly leave upward").

The log counts outflow per face for every kind of particle; this follows the flames by id.
For each pair of consecutive frames, a flame present in the first and gone in the second has
left the box (flames never turn back into air). Its face is the one its last position, moved
on by its velocity over one frame interval, is nearest to or beyond. So a flame that enters and
leaves between two frames is missed, and one frame is the resolution of the face.

Visible backflow: over the frames with t >= AFTER, the flames hotter than VISIBLE_K (where the
default colour ramp starts to glow) moving against the explosion direction, `--direction`
(default y+), as a share of the visible flames of all those frames together, and the largest
share of any one frame that holds at least MIN_VISIBLE visible flames.

    python studies/flame_exits.py RUN [RUN ...] [--direction y+]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from kazakami.analysis.runs import read_fields, read_run

VISIBLE_K = 700.0
AFTER = 0.5
MIN_VISIBLE = 100
FACES = ("x-", "x+", "y-", "y+", "z-", "z+")
AXES = {"x": 0, "y": 1, "z": 2}


def exit_faces(position: np.ndarray, velocity: np.ndarray, interval: float,
               size: np.ndarray) -> np.ndarray:
    """Index into FACES of the face each departing flame left through: the face its position
    moved on by `velocity * interval` is nearest to (most negative distance = furthest
    beyond)."""
    p = position + velocity * interval
    distance = np.concatenate([p, size - p], axis=1)[:, [0, 3, 1, 4, 2, 5]]
    return np.argmin(distance, axis=1)


def measure(run_dir: Path, direction: str) -> dict:
    run = read_run(run_dir, allow_unfinished=True)
    axis, sign = AXES[direction[0]], (1.0 if direction[1] == "+" else -1.0)
    size = np.asarray(run.domain_size, dtype=np.float64)
    interval = 1.0 / run.fps
    left = np.zeros(len(FACES), dtype=np.int64)
    left_visible = np.zeros(len(FACES), dtype=np.int64)
    visible_total = visible_back = 0
    worst = 0.0
    previous = None
    for _, path in run.frames:
        f = read_fields(path, ["position", "velocity", "temperature", "kind", "id", "time"])
        flames = f["kind"] == 1
        ids = f["id"][flames]
        pos = f["position"][flames].astype(np.float64)
        vel = f["velocity"][flames].astype(np.float64)
        temp = f["temperature"][flames]
        if previous is not None:
            gone = ~np.isin(previous["id"], ids)
            if gone.any():
                face = exit_faces(previous["pos"][gone], previous["vel"][gone], interval, size)
                left += np.bincount(face, minlength=len(FACES))
                hot = previous["temp"][gone] > VISIBLE_K
                left_visible += np.bincount(face[hot], minlength=len(FACES))
        if float(f["time"]) >= AFTER:
            visible = temp > VISIBLE_K
            back = visible & (sign * vel[:, axis] < 0)
            n_visible, n_back = int(np.count_nonzero(visible)), int(np.count_nonzero(back))
            visible_total += n_visible
            visible_back += n_back
            if n_visible >= MIN_VISIBLE:
                worst = max(worst, n_back / n_visible)
        previous = {"id": ids, "pos": pos, "vel": vel, "temp": temp}
    emitted = sum(e.count for e in run.explosions)
    return {"run": run.label, "emitted": emitted, "left": left, "left_visible": left_visible,
            "in_box_end": len(previous["id"]) if previous else 0,
            "visible_back": visible_back / visible_total if visible_total else float("nan"),
            "worst_frame": worst}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--direction", default="y+", choices=[a + s for a in "xyz" for s in "+-"])
    args = ap.parse_args(argv)
    print("| run | flames emitted / in the box at the end | left through "
          + " / ".join(FACES) + " (of them visible) | visible flames moving back: all frames /"
          " worst frame |")
    print("|---|---|---|---|")
    for run_dir in args.runs:
        m = measure(run_dir, args.direction)
        faces = " / ".join(f"{n:,} ({v:,})" for n, v in zip(m["left"], m["left_visible"]))
        print(f"| {m['run']} | {m['emitted']:,} / {m['in_box_end']:,} | {faces} | "
              f"{m['visible_back']:.3f} / {m['worst_frame']:.3f} |", flush=True)


if __name__ == "__main__":
    main()
