"""Does the `--resolution f` preview predict the full run? A convergence table over f.

Runs each scene at each resolution for the first `--duration` seconds (one `kazakami run`
subprocess per case, into `OUT/SCENE/fF`; finished cases are reused, stopped ones resumed),
then measures every case with `kazakami compare` (reference: the largest f of its scene) and
the step log, and prints one markdown table per scene:

- front p90 (at the end) and the mean flame velocity along the explosion's direction d,
- backflow (time average over t >= 0.5 s) and air drift (mean air velocity along d, averaged),
- outflow per face (totals over the run, as a share of the initial air), inflow in all,
- v_max (largest and median over steps), steps, wall time, wall corrections and the
  floor's vertical impulse on the gas beyond its push at rest (per unit of the initial air mass;
  in logs of 40a2d73, the momentum the wall-safety rule gave the gas),
- and each figure's ratio to the reference's.

    python benchmarks/resolution_convergence.py -o /tmp/conv            # the issue's table
    python benchmarks/resolution_convergence.py -o /tmp/conv --scenes fig9a-upwind \
        --resolutions 0.4 0.5 --duration 1 --set model.c_vis=0.2
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import harness
import numpy as np

from kazakami.analysis import compare_runs
from kazakami.analysis.runs import read_log

SIDES = ("x-", "x+", "y+", "z-", "z+")  # the open faces of the paper's scenes


def case_dir(out: Path, scene: str, f: float) -> Path:
    return out / scene / f"f{f:g}"


def run_case(out: Path, scene: str, f: float, duration: float, sets: list[str]) -> float:
    """Run (or resume, or reuse) one case; returns the wall time this call spent."""
    d = case_dir(out, scene, f)
    summary = d / "summary.json"
    if summary.exists() and not json.loads(summary.read_text()).get("interrupted"):
        return 0.0
    cmd = [str(Path(sys.executable).with_name("kazakami")), "run"]
    if (d / "checkpoints").exists():
        cmd += ["--resume", str(d), "-q"]
    else:
        cmd += [scene, "--resolution", f"{f:g}", "--duration", f"{duration:g}", "-o", str(d),
                "-q", "--force"]
        for s in sets:
            cmd += ["--set", s]
    t = time.perf_counter()
    print(f"[{time.strftime('%H:%M:%S')}] {' '.join(cmd[1:])}", flush=True)
    subprocess.run(cmd, check=True)
    return time.perf_counter() - t


def log_stats(run: Path) -> dict:
    fig = harness.log_figures(run)
    air0 = json.loads((run / "summary.json").read_text())["n_air_init"]
    stats = {
        "steps": fig["steps"], "v_max": fig["v_max"]["max"], "v_med": fig["v_max"]["median"],
        "wall_time": fig["wall_time"], "wall_corrections": fig["wall_corrections"],
        "inflow": sum(fig["inflow"].values()), "outflow": fig["outflow"], "air0": int(air0),
        "particle_steps": fig["particle_steps"],
    }
    if "wall_impulse" in fig:  # logs of 40a2d73: the wall-safety rule's momentum
        stats["wall_impulse"] = fig["wall_impulse"]
    log = read_log(run / "log.csv")
    if "wall_impulse_y" in log and len(log["dt"]):
        # the floor's push beyond what it carries at rest (the first step's rate: the
        # atmosphere's weight on the floor, the open top's support), over the whole run
        rest_rate = log["wall_impulse_y"][0] / log["dt"][0]
        stats["wall_impulse"] = float(np.sum(log["wall_impulse_y"]) - rest_rate * np.sum(log["dt"]))
    with open(run / "scene.toml", "rb") as fh:
        stats["air_mass"] = float(tomllib.load(fh)["air"]["mass"])
    return stats


def measure(out: Path, scene: str, resolutions: list[float]) -> list[dict]:
    runs = [case_dir(out, scene, f) for f in resolutions]
    runs = [r for r in runs if (r / "summary.json").exists()]
    if not runs:
        return []
    ref = max(runs, key=lambda r: float(r.name[1:]))
    cmp = compare_runs(runs, reference=ref, allow_unfinished=True)
    rows = []
    for rm in cmp.runs:
        f = float(rm.path.name[1:])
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
        for f in sorted(args.resolutions):
            for scene in args.scenes:
                run_case(args.out, scene, f, args.duration, args.set)
    report = {}
    for scene in args.scenes:
        rows = measure(args.out, scene, args.resolutions)
        if rows:
            print(table(scene, rows) + "\n", flush=True)
            report[scene] = rows
    (args.out / "convergence.json").write_text(json.dumps(report, indent=1, default=float))
    harness.print_footer(machine, children=True)  # the children: the `kazakami run`s
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
