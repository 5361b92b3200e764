"""The figures of a finished run's step log (`OUT/log.csv`): steps, particle-steps, dt and what
limited it, v_max, wall corrections, and the particles that left and entered through each face."""

from __future__ import annotations

import csv
from collections import Counter
from pathlib import Path

COUNT_COLUMNS = ("n_air", "n_flame", "n_wall", "n_pending")  # together: the live particles


def log_figures(run: Path) -> dict:
    """Totals and distributions over the steps of `run/log.csv`.

    particle_steps: the sum over steps of the live particles after each step (air, flames,
    walls and pending inflow: what a step loops over); wall_time: the log's last, the run
    loop's wall time with its frames, log and checkpoints."""
    import numpy as np

    from kazakami.analysis.runs import read_log
    from kazakami.scene.schema import FACE_NAMES

    path = Path(run) / "log.csv"
    log = read_log(path)  # the numeric columns of the complete rows
    with open(path, newline="") as f:
        limits = Counter(r["dt_limit"] for r in csv.DictReader(f) if None not in r.values())
    v = log["v_max"]
    figures = {
        "steps": len(v),
        "particle_steps": float(sum(np.sum(log[c]) for c in COUNT_COLUMNS)),
        "wall_time": float(log["wall_time"][-1]) if len(v) else 0.0,
        "dt_mean": float(np.mean(log["dt"])) if len(v) else None,
        "dt_limits": dict(limits.most_common()),
        "v_max": {"max": float(v.max()), "median": float(np.median(v)),
                  **{f"p{q}": float(np.percentile(v, q)) for q in (90, 99)}}
        if len(v) else None,
        "wall_corrections": int(np.sum(log["wall_corrections"])),
        "outflow": {f: int(np.sum(log[f"outflow_{f}"])) for f in FACE_NAMES},
        "inflow": {f: int(np.sum(log[f"inflow_{f}"])) for f in FACE_NAMES},
    }
    # the momentum the wall-safety rule gave the gas: one column in logs of 40a2d73, one per
    # axis since 6c257f6, none before
    if "wall_impulse" in log:
        figures["wall_impulse"] = float(np.sum(log["wall_impulse"]))
    if "wall_impulse_x" in log:
        figures["wall_impulse_xyz"] = [float(np.sum(log[f"wall_impulse_{a}"])) for a in "xyz"]
    return figures
