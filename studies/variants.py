"""Run one scene under several variants of its keys and tabulate how each one behaves.

Each variant is `NAME:KEY=VALUE[;KEY=VALUE...]` (keys as for `kazakami run --set`; `NAME:` alone
is the scene as it is). Runs go to `OUT/runs/NAME`, a plan of `kazakami.experiment` (finished
ones are reused, stopped ones resumed) and the table gives, per variant: steps and the limits
that bound them, v_max (largest, and median while the explosions emit and after), the flame
front p90 and backflow at the end, air drift, outflow and inflow as shares of the initial air,
wall corrections per million particle-steps, and the floor's push on the gas beyond its push at
rest (impulse per unit of initial air mass). `kazakami sheet` of the variants makes the contact
sheet.

    python studies/variants.py fig9a-upwind --resolution 0.4 --duration 2 -o /tmp/modes \\
        "insert:explosion[0].mode=insert" "ignite:" "instant:explosion[0].ignition_time=0"

Backs docs/model.md, "Explosions (§6)" (ignition against insertion).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from study_plan import SIDES, harness, log_stats, run_scenes

from kazakami.analysis import compare_runs
from kazakami.io.steplog import read_log
from kazakami.scene import load_scene


def parse_variant(text: str) -> tuple[str, list[str]]:
    name, _, rest = text.partition(":")
    if not name:
        raise SystemExit(f"bad variant {text!r}: expected NAME:KEY=VALUE[;KEY=VALUE...]")
    return name, [s for s in rest.split(";") if s.strip()]


def emission_window(run: Path) -> float:
    """End of the last explosion's emission, in seconds."""
    scene = load_scene(run / "scene.toml")
    return max((e.start + e.duration for e in scene.explosion), default=0.0)


def extra_stats(run: Path) -> dict:
    log = read_log(run / "log.csv")  # numeric columns only: the dt limits come from the harness
    fig = harness.log_figures(run)
    t = np.asarray(log["time"], float)
    v = np.asarray(log["v_max"], float)
    dt = np.asarray(log["dt"], float)
    end = emission_window(run)
    during, after = v[t <= end], v[t > end]
    impulse_y = np.asarray(log.get("wall_impulse_y", np.zeros_like(t)), float)
    rest_force = impulse_y[0] / dt[0] if len(dt) else 0.0  # the floor's push at rest
    return {
        "limits": fig["dt_limits"],
        "v_during": float(np.median(during)) if len(during) else float("nan"),
        "v_after": float(np.median(after)) if len(after) else float("nan"),
        "floor_excess": float(np.sum(impulse_y - rest_force * dt)),
        "mean_dt_ms": 1e3 * fig["dt_mean"],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("variants", nargs="+", metavar="NAME:KEY=VALUE;...")
    ap.add_argument("-o", "--out", type=Path, required=True)
    ap.add_argument("--resolution", type=float, default=1.0)
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--measure-only", action="store_true")
    args = ap.parse_args(argv)
    variants = [parse_variant(v) for v in args.variants]
    machine = harness.print_header(f"variants of {args.scene} at resolution {args.resolution:g}, "
                                   f"{args.duration:g} s: {', '.join(n for n, _ in variants)}")
    if not args.measure_only:
        duration = f"scene.duration={args.duration}"
        scenes = {name: load_scene(args.scene, overrides=[*sets, duration],
                                   resolution=args.resolution) for name, sets in variants}
        run_scenes(args.out, "variants", {"scene": args.scene, "resolution": args.resolution,
                                          "duration": args.duration}, scenes)
    runs = [args.out / "runs" / name for name, _ in variants
            if (args.out / "runs" / name / "summary.json").exists()]
    cmp = compare_runs(runs, reference=runs[0], allow_unfinished=True)
    head = ("| variant | steps (limits) | mean dt ms | v_max: max / during / after | front p90 "
            "| backflow | air drift | outflow % (" + ", ".join(SIDES) + ") | inflow % | wall "
            "corr. per M p-steps | floor push beyond rest, per air mass |")
    print(f"\n{args.scene} at resolution {args.resolution:g}, {args.duration:g} s\n\n{head}\n|"
          + "---|" * (head.count("|") - 1))
    rows = []
    for rm in cmp.runs:
        s, x = log_stats(rm.path), extra_stats(rm.path)
        air = s["air0"]
        counts = sorted(x["limits"].items(), key=lambda kv: -kv[1])
        limits = ", ".join(f"{k} {v}" for k, v in counts)
        outs = ", ".join(f"{100 * s['outflow'][f] / air:.1f}" for f in SIDES)
        print(f"| {rm.label} | {s['steps']} ({limits}) | {x['mean_dt_ms']:.2f} | "
              f"{s['v_max']:.1f} / {x['v_during']:.1f} / {x['v_after']:.1f} | "
              f"{rm.final['front_p90']:.2f} | {rm.averages['backflow']:.3f} | "
              f"{rm.averages['air_along']:+.3f} | {outs} | {100 * s['inflow'] / air:.1f} | "
              f"{1e6 * s['wall_corrections'] / s['particle_steps']:.2f} | "
              f"{x['floor_excess'] / (air * s['air_mass']):+.3f} |")
        rows.append({"variant": rm.label, **s, **x, "front_p90": rm.final["front_p90"],
                     "backflow": rm.averages["backflow"], "air_drift": rm.averages["air_along"]})
    (args.out / "variants.json").write_text(json.dumps(rows, indent=1, default=float))
    harness.print_footer(machine)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
