"""Does a lateral explosion cross the Fig. 9 box? (docs/reproduction.md, "Fig. 9: a flame that
crosses to side 2"; issue 25).

For each run folder, in fig9a's coordinates (each run translated so that its first explosion
sits at fig9a's source, (8, 3, 9.95)) and its (a) region (0 <= x < 49.8, y < 19.9,
|z - 9.95| < 9.95):

- the flame front, the 90th percentile of every flame's x, at the paper's frames;
- the visible share: flames hotter than 700 K (where the default colour ramp starts to glow)
  inside the (a) region, over all the flames the scene's sources emit;
- when the front first passes x = 49.8, and when the head (the 99th percentile) does;
- the longest stall of the front before it passes (or before the end):
  the longest span over which the front's running maximum rose by less than STALL_RISE;
- the flames' mean temperature and x-velocity at the last frame;
- flames pushed back near side 2: over frames 100-300, the flames within SIDE2_BAND of x = 49.8
  inside the (a) region, and the share of them moving toward x- (v_x < 0), over all frames
  together.

    python studies/fig9_crossing.py RUN [RUN ...] [--frames 5,20,100,160,200,300]

prints one markdown row per run (front / visible share at each frame, crossing time, stall).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from kazakami.analysis.runs import read_fields, read_run

FIG9A_SOURCE = np.array([8.0, 3.0, 9.95])
FIG9A_SIZE = np.array([49.8, 19.9, 19.9])
VISIBLE_K = 700.0
STALL_RISE = 0.5
SIDE2_BAND = 5.0
SIDE2_FRAMES = (100, 300)
PAPER_FRAMES = (5, 20, 100, 160, 200, 300)


def in_region_a(position: np.ndarray) -> np.ndarray:
    """Rows inside the (a) region, in fig9a's coordinates."""
    x, y, z = position[:, 0], position[:, 1], position[:, 2]
    return (x >= 0) & (x < FIG9A_SIZE[0]) & (y < FIG9A_SIZE[1]) \
        & (np.abs(z - FIG9A_SOURCE[2]) < FIG9A_SIZE[2] / 2)


def longest_stall(times: np.ndarray, front: np.ndarray, rise: float = STALL_RISE) -> float:
    """The longest span [t_i, t_j] over which max(front[i..j]) - front[i] < `rise`, over the
    frames that hold flames."""
    keep = np.isfinite(front)
    times, front = times[keep], front[keep]
    best = 0.0
    for i in range(len(front)):
        top = np.maximum.accumulate(front[i:]) - front[i]
        stalled = np.flatnonzero(top >= rise)
        j = stalled[0] - 1 + i if len(stalled) else len(front) - 1
        best = max(best, times[j] - times[i])
    return float(best)


def first_time(times: np.ndarray, series: np.ndarray, level: float) -> float | None:
    """The first time at which `series` reaches `level`, None if it never does."""
    reached = np.flatnonzero(series >= level)
    return float(times[reached[0]]) if len(reached) else None


def measure(run_dir: Path) -> dict:
    run = read_run(run_dir, allow_unfinished=True)
    shift = FIG9A_SOURCE - np.asarray(run.explosions[0].position)
    emitted = sum(e.count for e in run.explosions)
    times, fronts, heads, visible = [], [], [], []
    near_side2 = pushed_back = 0
    for number, path in run.frames:
        f = read_fields(path, ["position", "kind", "temperature", "velocity", "time"])
        flames = f["kind"] == 1
        pos = f["position"][flames].astype(np.float64) + shift
        temp, vx = f["temperature"][flames], f["velocity"][flames][:, 0]
        inside = in_region_a(pos)
        times.append(float(f["time"]))
        fronts.append(float(np.percentile(pos[:, 0], 90)) if len(pos) else np.nan)
        heads.append(float(np.percentile(pos[:, 0], 99)) if len(pos) else np.nan)
        visible.append(np.count_nonzero(inside & (temp > VISIBLE_K)) / emitted)
        if SIDE2_FRAMES[0] <= number <= SIDE2_FRAMES[1]:
            near = inside & (pos[:, 0] >= FIG9A_SIZE[0] - SIDE2_BAND)
            near_side2 += int(np.count_nonzero(near))
            pushed_back += int(np.count_nonzero(near & (vx < 0)))
    last = {"T": float(temp.mean()) if len(temp) else np.nan,
            "vx": float(vx.mean()) if len(vx) else np.nan}
    times, fronts, heads = np.array(times), np.array(fronts), np.array(heads)
    numbers = np.array([n for n, _ in run.frames])
    crossed = np.flatnonzero(fronts >= FIG9A_SIZE[0])
    t_cross = first_time(times, fronts, FIG9A_SIZE[0])
    t_head = first_time(times, heads, FIG9A_SIZE[0])
    end = crossed[0] + 1 if len(crossed) else np.count_nonzero(np.isfinite(fronts))
    return {
        "run": run.label, "numbers": numbers, "front": fronts, "visible": np.array(visible),
        "t_cross": t_cross, "t_head": t_head, "stall": longest_stall(times[:end], fronts[:end]),
        "last": last, "steps": run.steps,
        "side2": (near_side2, pushed_back / near_side2 if near_side2 else np.nan),
    }


def row(m: dict, frames) -> str:
    cells = []
    for k in frames:
        at = np.flatnonzero(m["numbers"] == k)
        cells.append(f"{m['front'][at[0]]:.1f} / {100 * m['visible'][at[0]]:.0f}%"
                     if len(at) else "–")
    cross, head = (f"{m[k]:.1f} s" if m[k] is not None else "no" for k in ("t_cross", "t_head"))
    last = m["last"]
    return (f"| {m['run']} | " + " | ".join(cells) + f" | {cross} | {head} | {m['stall']:.1f} s | "
            f"{last['T']:.0f} K, {last['vx']:+.2f} | {m['side2'][0]:,}, {m['side2'][1]:.3f} | "
            f"{m['steps']} |")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--frames", default=",".join(map(str, PAPER_FRAMES)))
    args = ap.parse_args(argv)
    frames = [int(k) for k in args.frames.split(",")]
    print("| run | " + " | ".join(f"frame {k}: front / visible" for k in frames)
          + " | front past 49.8 | head (p99) past 49.8 | longest stall"
          + " | last frame: flame T, v_x | near side 2, share pushed back | steps |")
    print("|---|" + "---|" * (len(frames) + 6))
    for run_dir in args.runs:
        print(row(measure(run_dir), frames), flush=True)


if __name__ == "__main__":
    main()
