"""Does the `--resolution f` preview predict the full run? A convergence table over f.

Runs each scene at each resolution for the first `--duration` seconds (a plan of
`kazakami.experiment`, into `OUT/runs/SCENE-fF`; finished cases are reused, stopped ones resumed),
then measures every case with `kazakami compare` (reference: the largest f of its scene) and
the step log, and prints one markdown table per scene:

- front p90 (at the end) and the mean flame velocity along the explosion's direction d,
- backflow (time average over t >= 0.5 s) and air drift (mean air velocity along d, averaged),
- outflow per face (totals over the run, as a share of the initial air), inflow in all,
- v_max (largest and median over steps), steps, wall time, wall corrections and the
  floor's vertical impulse on the gas beyond its push at rest (per unit of the initial air mass;
  in logs of 40a2d73, the momentum the wall-safety rule gave the gas),
- and each figure's ratio to the reference's.

    python studies/resolution_convergence.py -o /tmp/conv            # the issue's table
    python studies/resolution_convergence.py -o /tmp/conv --scenes fig9a-upwind \
        --resolutions 0.4 0.5 --duration 1 --set model.c_vis=0.2

Backs docs/history/reproduction.md, "Does a preview predict the full run? (issue 12)", and
docs/model.md, "Walls that hold".
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from study_plan import SIDES, harness, log_stats, run_scenes

from kazakami.analysis import compare_runs
from kazakami.scene import load_scene


def case_name(scene: str, f: float) -> str:
    return f"{scene}-f{f:g}"


def run_cases(out: Path, scenes: list[str], resolutions: list[float], duration: float,
              sets: list[str]) -> None:
    """Run (or resume, or reuse) every case, smallest f first."""
    cases = {case_name(scene, f): load_scene(scene, overrides=[*sets, f"scene.duration={duration}"],
                                             resolution=f)
             for f in sorted(resolutions) for scene in scenes}
    run_scenes(out, "resolution_convergence", {"duration": duration, "set": sets}, cases)


def measure(out: Path, scene: str, resolutions: list[float]) -> list[dict]:
    by_run = {out / "runs" / case_name(scene, f): f for f in resolutions}
    runs = [r for r in by_run if (r / "summary.json").exists()]
    if not runs:
        return []
    ref = max(runs, key=by_run.get)
    cmp = compare_runs(runs, reference=ref, allow_unfinished=True)
    rows = []
    for rm in cmp.runs:
        f = by_run[rm.path]
        s = rm.series
        stats = log_stats(rm.path)
        rows.append({
            "f": f, "front_p90": rm.final["front_p90"], "front_mean": rm.final["front_mean"],
            "backflow": rm.averages["backflow"], "air_drift": rm.averages["air_along"],
            "discrepancy": rm.averages["discrepancy"], "flames_end": int(s.n_flame[-1]),
            **stats,
        })
    return sorted(rows, key=lambda r: r["f"])


def _ratio(v, ref):
    return f"{v / ref:.2f}" if ref not in (0, None) and np.isfinite(ref) else "–"


def table(scene: str, rows: list[dict]) -> str:
    ref = rows[-1]
    head = ("| f | air | steps | v_max (max / median) | front p90 | backflow | air drift | "
            "outflow % of air (" + ", ".join(SIDES) + ") | inflow % | wall corr. per M "
            "p-steps | floor impulse per air mass | discrepancy |")
    lines = [f"**{scene}**, reference f = {ref['f']:g} (ratios to it in brackets)", "", head,
             "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        air = r["air0"]
        outs = ", ".join(f"{100 * r['outflow'][f] / air:.1f}" for f in SIDES)
        imp = r.get("wall_impulse")
        imp_txt = "–" if imp is None else f"{imp / (air * r['air_mass']):.3f}"
        lines.append(
            f"| {r['f']:g} | {air:,} | {r['steps']} ({_ratio(r['steps'], ref['steps'])}) | "
            f"{r['v_max']:.1f} / {r['v_med']:.1f} | {r['front_p90']:.2f} "
            f"({_ratio(r['front_p90'], ref['front_p90'])}) | {r['backflow']:.3f} | "
            f"{r['air_drift']:+.3f} | {outs} | {100 * r['inflow'] / air:.1f} | "
            f"{1e6 * r['wall_corrections'] / r['particle_steps']:.1f} | {imp_txt} | "
            f"{r['discrepancy']:.3f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-o", "--out", type=Path, required=True, help="folder of the runs")
    ap.add_argument("--scenes", nargs="+", default=["fig9a-upwind", "fig8-upwind"])
    ap.add_argument("--resolutions", nargs="+", type=float, default=[0.3, 0.4, 0.5, 0.7, 1.0])
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--measure-only", action="store_true", help="run nothing new")
    args = ap.parse_args(argv)
    machine = harness.print_header(f"resolution convergence: {', '.join(args.scenes)} at f = "
                                   f"{', '.join(f'{f:g}' for f in args.resolutions)}")
    if not args.measure_only:
        run_cases(args.out, args.scenes, args.resolutions, args.duration, args.set)
    report = {}
    for scene in args.scenes:
        rows = measure(args.out, scene, args.resolutions)
        if rows:
            print(table(scene, rows) + "\n", flush=True)
            report[scene] = rows
    (args.out / "convergence.json").write_text(json.dumps(report, indent=1, default=float))
    harness.print_footer(machine)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
