"""Where an upwind run's speed sits: the gas by distance from the nearest open face, and the
pending inflow particles (how they move, and how far they coast along the face).

Reads the frames of a finished run (those that hold the air) and prints, per frame, the rms
speed of the non-pending fluid within 0.5 of an open face and deeper than 5; the pending
particles' median inward speed `u_n` and tangential speed `|u_t|` (against the nearest open
face); and how far a pending particle moves along the face before it is released (`2 r /
u_n` at its speed `|u_t|`, §4.4). A pending particle feels nothing, so that is how far it
pushes through the face layer unopposed. Used to show why the paper's upwind rule takes more
steps than Table 1 (docs/reproduction.md).

    python studies/face_churn.py runs/fig9a-upwind [--every 5]

Backs docs/history/reproduction.md, "Whole runs at full resolution (issue 12)" (how the clones
stir the faces).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from study_plan import harness

from kazakami.boundaries import open_faces
from kazakami.io.frames import has_air, list_frames, read_frame
from kazakami.scene.loader import load_scene
from kazakami.scene.schema import FACE_NAMES


def face_frame(frame: dict, faces: list[int]) -> dict:
    """The figures of one frame (see the module docstring)."""
    box = np.asarray(frame["domain_size"], np.float64)
    pos, vel = np.asarray(frame["position"], np.float64), np.asarray(frame["velocity"], np.float64)
    fluid = frame["kind"] != 2
    pending = np.asarray(frame["pending"], bool) & fluid
    # signed distance to each open face (inside > 0) and the inward normal speed
    axes = np.array([k // 2 for k in faces])
    inward = np.array([1.0 if k % 2 == 0 else -1.0 for k in faces])
    plane = np.array([0.0 if k % 2 == 0 else box[k // 2] for k in faces])
    d_b = (pos[:, axes] - plane) * inward
    nearest = np.argmin(d_b, axis=1)
    rows = np.arange(len(pos))
    d_near = d_b[rows, nearest]
    u_n = vel[rows, axes[nearest]] * inward[nearest]
    speed2 = (vel ** 2).sum(axis=1)
    u_t = np.sqrt(np.maximum(speed2 - u_n ** 2, 0.0))
    gas = fluid & ~pending
    shell, deep = gas & (d_near < 0.5), gas & (d_near > 5.0)
    coast = 2.0 * frame["radius"][pending] / np.maximum(u_n[pending], 1e-9) * u_t[pending]
    return {
        "time": float(frame["time"]),
        "rms_shell": float(np.sqrt(speed2[shell].mean())) if shell.any() else np.nan,
        "rms_deep": float(np.sqrt(speed2[deep].mean())) if deep.any() else np.nan,
        "pending": int(pending.sum()),
        "u_n": float(np.median(u_n[pending])) if pending.any() else np.nan,
        "u_t": float(np.median(u_t[pending])) if pending.any() else np.nan,
        "coast_median": float(np.median(coast)) if pending.any() else np.nan,
        "coast_p90": float(np.percentile(coast, 90)) if pending.any() else np.nan,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="a finished run folder")
    ap.add_argument("--every", type=int, default=1, help="every n-th frame holding the air")
    args = ap.parse_args(argv)
    machine = harness.print_header(f"face_churn {args.run}")
    is_open = open_faces(load_scene(args.run / "scene.toml"))
    faces = [k for k, face_open in enumerate(is_open) if face_open]
    frames = []
    for path in list_frames(args.run):
        with np.load(path) as z:
            if has_air(z):
                frames.append(path)
    print(f"{args.run}: open faces {', '.join(FACE_NAMES[k] for k in faces)}")
    print("| t (s) | rms speed within 0.5 of a face | deeper than 5 | pending | u_n | |u_t| | "
          "coast along the face, median / p90 |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for path in frames[:: args.every]:
        r = face_frame(read_frame(path), faces)
        if not r["pending"]:
            continue
        print(f"| {r['time']:.1f} | {r['rms_shell']:.2f} | {r['rms_deep']:.2f} | "
              f"{r['pending']:,} | {r['u_n']:.2f} | {r['u_t']:.2f} | "
              f"{r['coast_median']:.2f} / {r['coast_p90']:.2f} |")
    harness.print_footer(machine)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
