"""A whole scene through the normal run loop, timed: what `kazakami run SCENE` costs end to end.

The scene is loaded as `kazakami run` loads it (`--resolution`, `--duration`, `--set`), the
`Simulation` is built (the settle included) and run with `kazakami.run(sim, OUT)`, which writes the
frames, the log and the checkpoints. Then OUT/log.csv is read and the script prints the steps,
wall time, seconds per step, particle-steps/s, mean dt and how often each limit set it, v_max
percentiles, wall corrections (in all and per million particle-steps), outflow and inflow per
face, the bytes left in OUT, peak memory, and the scene's row of the paper's Table 1 if it has
one.

    python benchmarks/full_run.py demo --duration 0.3
    python benchmarks/full_run.py fig9a-upwind --resolution 0.4 --duration 2 -o /tmp/r --json r.json
    python benchmarks/full_run.py benchmarks/scenes/fig9a_a71bc76.toml --baseline a71bc76
    python benchmarks/full_run.py benchmarks/scenes/fig9a_a71bc76.toml --baseline a71bc76 \
        --set-checkout 'boundary.upwind.hot_exit="top"'

With `--baseline COMMIT` the script runs the scene twice per round in subprocesses, once with
COMMIT's code (its `src/`, extracted beside the checkout: `harness.baseline`) and once with the
checkout's, alternating which goes first, and prints the ratio of their stepping times (the run
loop, frames written, the settle excluded), step counts and wall corrections. Each side first
runs a short `demo` so that numba's cache of its code is warm. `--set-checkout` sets a key on
the checkout's side only: one the baseline did not have, to hold the physics equal.

A Table 1 run (`fig9a-upwind`, ...) is compared with its own row; a bare domain name (`fig9a`,
kazakami's defaults) with the row of the paper's upwind run of that domain. The paper timed
its whole runs at full resolution on a 4-core Core i7, so only a run at resolution 1 for the
scene's whole duration is comparable, and then only across machines.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import harness
from harness.baseline import baseline_env, baseline_src, resolve
from harness.stages import StageTimer

BAD_INPUT, FAILURE = 2, 1  # as `kazakami run`


def table1_row(name: str) -> tuple[dict, str] | None:
    """The paper's Table 1 row of scene `name` (and the run it belongs to): its own, or for a
    bare domain name the row of the paper's upwind run of that domain."""
    from kazakami.scene.paper import table1

    rows = {r["scene"]: r for r in table1()}
    for run in (name, f"{name}-upwind"):
        if run in rows:
            return rows[run], run
    return None


def folder_bytes(folder: Path) -> dict[str, int]:
    """Bytes per entry of `folder` (files, and folders in all), and the total."""
    sizes = {p.name: sum(f.stat().st_size for f in ([p] if p.is_file() else p.rglob("*"))
                         if f.is_file())
             for p in sorted(folder.iterdir())}
    return {**sizes, "total": sum(sizes.values())}


def measure(scene, out: Path) -> dict:
    """Build and run `scene` into `out`; the timings, memory and log figures."""
    import kazakami
    from kazakami.simulation import Simulation

    base_rss = harness.rss_bytes()
    peak_reset = harness.reset_peak()
    with harness.stopwatch() as build:
        sim = Simulation(scene, progress=True)
    timer = StageTimer()
    timer.patch(sim, "step", "step")  # the steps alone, without writing frames and the log
    with harness.stopwatch() as run:
        summary = kazakami.run(sim, out)
    peak = harness.peak_rss_bytes()
    log = harness.log_figures(out)
    steps, particle_steps = log["steps"], log["particle_steps"]
    s = sim.settle
    return {
        "scene": scene.scene.name, "duration": scene.scene.duration,
        "interrupted": summary.interrupted, "frames": summary.frames,
        "n_air_init": int(sim.n_air_init), "counts_end": sim.counts(),
        "build_s": build.wall_s,
        "settle": {"method": s.method, "seconds": s.seconds, "cached": s.cached,
                   "iterations": s.iterations, "removed": s.removed},
        "wall_s": summary.wall_time, "in_step_s": timer.current.get("step", 0.0),
        "cpu_per_wall": run.cpu_s / run.wall_s, "other_cores": run.other_cores,
        "seconds_per_step": summary.wall_time / max(steps, 1),
        "particle_steps_per_s": particle_steps / summary.wall_time,
        "wall_corrections_per_million_particle_steps":
            1e6 * log["wall_corrections"] / max(particle_steps, 1.0),
        "log": log,
        "bytes": folder_bytes(out),
        "memory": {"baseline_rss_mib": base_rss / harness.MIB, "peak_reset": peak_reset,
                   "peak_rss_mib": peak / harness.MIB,
                   "peak_above_baseline_bytes_per_particle":
                       (peak - base_rss) / max(sim.particles.n, 1) if peak_reset else None},
    }


def paper_comparison(r: dict, name: str, comparable: bool) -> dict | None:
    found = table1_row(name)
    if found is None:
        return None
    row, run = found
    particles = row["air"] + row["wall"]
    return {"run": run, "row": row, "comparable": comparable,
            "particle_steps_per_s": particles / row["seconds_per_step"],
            "steps_ratio": r["log"]["steps"] / row["steps"],
            "seconds_per_step_ratio": r["seconds_per_step"] / row["seconds_per_step"]}


def print_report(r: dict) -> None:
    log, mem, s = r["log"], r["memory"], r["settle"]
    print()
    print(f"{r['scene']}: {r['duration']:g} s simulated, {r['frames']} frames"
          + (" (stopped by Ctrl-C)" if r["interrupted"] else "")
          + f"; air at t = 0: {r['n_air_init']:,}; at the end: "
          + ", ".join(f"{k[2:]} {v:,}" for k, v in r["counts_end"].items()))
    settle = "from the cache" if s["cached"] else f"{s['iterations']:,} evaluations"
    print(f"build Simulation      {r['build_s']:8.2f} s (settle {s['method']}: "
          f"{s['seconds']:.2f} s, {settle})")
    print(f"steps                 {log['steps']:8,}")
    print(f"wall time             {r['wall_s']:8.2f} s ({r['in_step_s']:.2f} s in step(), the "
          f"rest writing frames, log and checkpoints)")
    print(f"seconds per step      {r['seconds_per_step']:8.4f}")
    print(f"particle-steps/s      {r['particle_steps_per_s'] / 1e6:8.2f} M "
          f"({log['particle_steps']:,.0f} particle-steps)")
    print(f"CPU s per wall s      {r['cpu_per_wall']:8.2f} (other processes: "
          f"{'?' if r['other_cores'] is None else format(r['other_cores'], '.2f')} cores)")
    print(f"mean dt               {log['dt_mean']:8.2e} s; limited by "
          + ", ".join(f"{k} {v:,}" for k, v in log["dt_limits"].items()))
    v = log["v_max"]
    print(f"v_max                 median {v['median']:.2f}, p90 {v['p90']:.2f}, p99 "
          f"{v['p99']:.2f}, max {v['max']:.2f}")
    print(f"wall corrections      {log['wall_corrections']:8,} "
          f"({r['wall_corrections_per_million_particle_steps']:.2f} per million particle-steps)"
          + ("; wall impulse (x, y, z) " + ", ".join(f"{v:.4g}" for v in log["wall_impulse_xyz"])
             if "wall_impulse_xyz" in log else ""))
    faces = list(log["outflow"])
    print(f"{'per face':22}" + "".join(f"{f:>11}" for f in faces) + f"{'all':>12}")
    for what in ("outflow", "inflow"):
        print(f"  {what:20}" + "".join(f"{log[what][f]:11,}" for f in faces)
              + f"{sum(log[what].values()):12,}")
    b = r["bytes"]
    print(f"bytes in OUT          {b['total'] / harness.MIB:8.1f} MiB ("
          + ", ".join(f"{k} {v / harness.MIB:.1f}" for k, v in b.items() if k != "total") + ")")
    per = mem["peak_above_baseline_bytes_per_particle"]
    print(f"peak memory           {mem['peak_rss_mib']:8.0f} MiB resident (baseline after "
          f"imports {mem['baseline_rss_mib']:.0f} MiB"
          + ("" if per is None else f"; {per:.0f} B per particle above it") + ")")
    p = r.get("paper")
    if p is None:
        print("paper: no Table 1 row for this scene")
        return
    row = p["row"]
    print(f"paper, Table 1 row {row['figure']} ({p['run']}, {row['setting']}): "
          f"{row['air']:,} air + {row['wall']:,} wall, {row['flame']:,} flames, {row['steps']:,} "
          f"steps, {row['seconds']:,.0f} s, {row['seconds_per_step']} s/step = "
          f"{p['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s (air + wall; 4-core i7)")
    print(f"  this run: {p['steps_ratio']:.3f} x the paper's steps, "
          f"{p['seconds_per_step_ratio']:.3f} x its seconds per step"
          + ("" if p["comparable"] else "  <-- not the paper's run (resolution, duration or "
                                        "--set differ): not comparable"))


def _child(argv: list[str], src: Path | None, json_path: str | None) -> dict | None:
    """Run this script on `argv` in a subprocess with the code of `src` (None: the
    checkout's); its figures, or None where it failed."""
    cmd = [sys.executable, os.path.abspath(__file__), *argv]
    if json_path is not None:
        cmd += ["--json", json_path]
    proc = subprocess.run(cmd, env=baseline_env(src), check=False)
    if proc.returncode != 0 or json_path is None:
        return None
    with open(json_path) as f:
        return json.load(f)


def compare(args, argv: list[str], checkout_argv: list[str]) -> int:
    """`--baseline`: the scene with the baseline's code (on `argv`) and the checkout's (on
    `checkout_argv`), `--rounds` times, alternating which runs first; prints both and their
    ratio."""
    sha = resolve(args.baseline)
    src = baseline_src(sha)
    sides = {f"baseline {sha[:8]}": src, "checkout": None}
    side_argv = {f"baseline {sha[:8]}": argv, "checkout": checkout_argv}
    machine = harness.print_header(f"full run against baseline {sha[:8]} ({src}): "
                                   f"{' '.join(argv)}, {args.rounds} round(s)")
    if not args.no_warmup:
        for name, s in sides.items():
            print(f"\n--- warm-up ({name}): demo, 0.05 s", flush=True)
            _child(["demo", "--duration", "0.05"], s, None)
    results = {name: [] for name in sides}
    with tempfile.TemporaryDirectory(prefix="kazakami-full-run-cmp-") as tmp:
        for k in range(args.rounds):
            order = list(sides) if k % 2 == 0 else list(sides)[::-1]
            for name in order:
                print(f"\n--- round {k + 1}: {name}", flush=True)
                r = _child(side_argv[name], sides[name],
                           str(Path(tmp) / f"{k}-{len(results[name])}.json"))
                if r is None:
                    print(f"full_run: error: the {name} run failed", file=sys.stderr)
                    return FAILURE
                results[name].append(r)
    print("\n" + f"{'':22}{'steps':>8}{'stepping s':>12}{'in step() s':>12}{'M p-steps/s':>12}"
          f"{'wall corr.':>11}{'peak B/p':>9}{'other cores':>12}")
    for name, rs in results.items():
        for r in rs:
            mem = r["memory"]["peak_above_baseline_bytes_per_particle"]
            oc = r["other_cores"]
            print(f"{name:22}{r['log']['steps']:8,}{r['wall_s']:12.1f}{r['in_step_s']:12.1f}"
                  f"{r['particle_steps_per_s'] / 1e6:12.2f}{r['log']['wall_corrections']:11,}"
                  f"{'?' if mem is None else format(mem, '.0f'):>9}"
                  f"{'?' if oc is None else format(oc, '.2f'):>12}")
    base, new = results.values()
    ratio = harness.median([r["wall_s"] for r in base]) / harness.median([r["wall_s"] for r in new])
    in_step = (harness.median([r["in_step_s"] for r in base])
               / harness.median([r["in_step_s"] for r in new]))
    steps = harness.median([r["log"]["steps"] for r in new]) / harness.median(
        [r["log"]["steps"] for r in base])
    print(f"\nstepping time, baseline / checkout: {ratio:.3f}x (in step(): {in_step:.3f}x); "
          f"steps, checkout / baseline: {steps:.4f}")
    harness.print_footer(machine, children=True)
    harness.write_json(args.json, {"baseline": sha, "rounds": args.rounds, "argv": argv,
                                   "checkout_argv": checkout_argv,
                                   "ratio_stepping": ratio, "ratio_in_step": in_step,
                                   "steps_ratio": steps, "runs": results, "machine": machine})
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene", help="a .toml path or a built-in name (kazakami scenes)")
    ap.add_argument("--resolution", type=float, metavar="F",
                    help="coarser preview, 0 < F <= 1 (as kazakami run)")
    ap.add_argument("--duration", type=float, metavar="T",
                    help="simulated seconds (overrides scene.duration)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=TOML",
                    help="override a scene key, e.g. --set air.settle=none")
    ap.add_argument("-o", "--output", metavar="OUT",
                    help="run folder; refused if it holds a run (default: a temporary folder, "
                         "deleted at the end)")
    ap.add_argument("--json", metavar="PATH", help="also write the figures as JSON ('-': stdout)")
    ap.add_argument("--baseline", metavar="COMMIT",
                    help="also run COMMIT's code beside the checkout's and print the ratio")
    ap.add_argument("--set-checkout", action="append", default=[], metavar="KEY=TOML",
                    help="with --baseline: a --set for the checkout's side only (a key the "
                         "baseline lacks, to give both sides the same physics)")
    ap.add_argument("--rounds", type=int, default=1,
                    help="with --baseline: runs of each, alternating which goes first")
    ap.add_argument("--no-warmup", action="store_true",
                    help="with --baseline: skip the short demo run that warms numba's cache")
    args = ap.parse_args(argv)
    if args.baseline:
        if args.output:
            print("full_run: error: --baseline runs into temporary folders: leave -o out",
                  file=sys.stderr)
            return BAD_INPUT
        child = [args.scene]
        for flag, value in (("--resolution", args.resolution), ("--duration", args.duration)):
            if value is not None:
                child += [flag, str(value)]
        for kv in args.set:
            child += ["--set", kv]
        checkout_child = child + [a for kv in args.set_checkout for a in ("--set", kv)]
        return compare(args, child, checkout_child)
    if args.set_checkout:
        print("full_run: error: --set-checkout needs --baseline (else use --set)",
              file=sys.stderr)
        return BAD_INPUT

    from kazakami.cli import _load  # the scene exactly as `kazakami run` loads it
    from kazakami.io.output_folder import OutputFolderError, holds_run
    from kazakami.scene import SceneError

    try:
        scene = _load(args)
    except SceneError as exc:
        print(f"full_run: error: {exc}", file=sys.stderr)
        return BAD_INPUT
    with tempfile.TemporaryDirectory(prefix="kazakami-full-run-") as tmp:
        out = Path(args.output) if args.output else Path(tmp) / scene.scene.name
        try:
            if holds_run(out):
                raise OutputFolderError(f"-o {out} already holds a run: choose another folder, "
                                        "or leave -o out for a temporary one")
            out.parent.mkdir(parents=True, exist_ok=True)  # kazakami.run claims `out` itself
        except OutputFolderError as exc:
            print(f"full_run: error: {exc}", file=sys.stderr)
            return BAD_INPUT
        except OSError as exc:
            print(f"full_run: error: cannot create {out}: {exc.strerror}", file=sys.stderr)
            return FAILURE
        machine = harness.print_header(
            f"full run: {args.scene}, resolution {args.resolution or 1:g}, "
            f"{scene.scene.duration:g} s" + (f", --set {' '.join(args.set)}" if args.set else ""))
        report = measure(scene, out)
    report["output"] = args.output
    comparable = args.resolution in (None, 1.0) and args.duration is None and not args.set
    report["paper"] = paper_comparison(report, args.scene, comparable)
    report["code"] = harness.code_fingerprint(skip=())
    import kazakami

    report["code"]["package"] = str(Path(kazakami.__file__).resolve().parent)
    print_report(report)
    harness.print_footer(machine)
    harness.write_json(args.json, {**report, "machine": machine, "args": vars(args)})
    return 0


if __name__ == "__main__":
    sys.exit(main())
