"""Does the cost of a step grow linearly with the particle count? Particle-steps/s of the full
`Simulation.step()` at ~100k, ~300k and ~1M air and on the Fig. 11 domain (2,560,410 air).

Every case is the built-in scene's default setting (upwind inflow on the five open faces, a
wall below) with `air.settle = "none"` (the §4.2 lattice, no minimisation), an explosion
emitting, measured like the emission case of `benchmarks/step_throughput.py` and by its own
worker (imported, not copied): a fresh subprocess per case, so that the peak memory is the
case's own; kernels compiled first on the tiny `demo` scene; the scene advanced until enough
flames exist, then `--steps` steps measured (median); per step, the cores other processes
used, from /proc/stat.

- **100k, 300k**: fig9a's domain scaled down at its 2.5 : 1 : 1 aspect to about that many air
  particles (the explosion keeps fig9a's centre, radius and velocity); any `NNNk` / `N.NM`
  case name gives such a domain. **1M**: fig9a as it is (951,336 air + 13,213 wall).
  **fig11**: the built-in Fig. 11 domain (2,560,410 air + 15,805 wall).
- **Emission in proportion**: flames cost ~8x an air particle in the pair pass, so a fixed
  flame count would weigh ten times more at 100k than at 1M. Each case gets fig9a's emission
  rate per particle (50,000 flames per second per 964,549 particles: the counts of the
  explosions that start first, scaled) and is measured once it holds the flame share of the
  fig9a emission benchmark (3,000 per 964,549). `--scene-emission` keeps every scene's own
  count and uses a fixed `--flames-first`.

    python benchmarks/scaling.py                          # 100k, 300k, 1M, fig11; 5 steps each
    python benchmarks/scaling.py --cases 100k,300k --steps 8 --json scaling.json
    python benchmarks/scaling.py --wait-idle 240          # wait for a quiet machine per case

The spread is max / min of the cases' median particle-steps/s (target: within 25 %, <= 1.25).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import harness
from harness.cases import DEFAULT_CASES, SPREAD_TARGET, case_spec
from harness.stages import summarise_case

# each case runs in its own process: the worker mode of step_throughput.py
STEP_THROUGHPUT = str(Path(__file__).with_name("step_throughput.py"))

def _worker_argv(spec: dict, args) -> list[str]:
    flames = spec.get("flames_first", args.flames_first)
    argv = ["--_worker", "emission", "--scene", spec["scene"], "--threads", str(args.threads),
            "--jit-scene", "demo", "--steps", str(args.steps), "--warmup", str(args.warmup),
            "--flames-first", str(flames), "--max-preroll", str(args.max_preroll),
            "--wait-idle", str(args.wait_idle), "--no-diagnose"]
    for o in [*spec["overrides"], *args.set]:
        argv += ["--set", o]
    return argv


def run_case(spec: dict, args) -> dict:
    t0 = time.perf_counter()
    raw = harness.run_worker(STEP_THROUGHPUT, _worker_argv(spec, args))
    summary = summarise_case([raw])
    stages = summary["stages_median_s"]
    return {
        "case": spec["name"], "scene": spec["scene"], "overrides": raw["overrides"],
        "flames_first": spec.get("flames_first", args.flames_first),
        "particles": summary["particles_median"],
        "flames": [summary["flames_min"], summary["flames_max"]],
        "steps": summary["steps_measured"], "preroll_steps": raw["preroll_steps"],
        "preroll_stop": raw["preroll_stop"],
        "median_s_per_step": summary["median_s_per_step"],
        "particle_steps_per_s": summary["median_particle_steps_per_s"],
        "uncontended_steps": summary["idle_steps"],
        "uncontended_particle_steps_per_s": summary["idle_median_particle_steps_per_s"],
        "other_cores": summary["median_other_cores"],
        "peak_bytes_per_particle": summary["peak_bytes_per_particle"],
        "dt_median": summary["dt_median"], "dt_limits": summary["dt_limits"],
        "stages_median_s": {k: stages.get(k) for k in ("bin", "pair_pass", "boundaries")},
        "build_s": summary["build_s"], "wall_s": time.perf_counter() - t0,
        "code": summary["code"], "threads": summary["threads"],
    }


def spread(values) -> float | None:
    v = [x for x in values if x]
    return max(v) / min(v) if len(v) > 1 else None


def print_table(results: list[dict]) -> None:
    w = 14
    names = [r["case"] for r in results]
    rows = [
        ("particles (median)", lambda r: f"{r['particles']:,.0f}"),
        ("flames in measured steps", lambda r: "{:,}-{:,}".format(*r["flames"])),
        ("steps measured", lambda r: f"{r['steps']}"),
        ("median s/step", lambda r: f"{r['median_s_per_step']:.3f}"),
        ("particle-steps/s", lambda r: f"{r['particle_steps_per_s'] / 1e6:.2f} M"),
        ("  uncontended steps", lambda r: f"{r['uncontended_steps']}"),
        ("  uncontended p-steps/s", lambda r: "-" if not r["uncontended_steps"] else
         f"{r['uncontended_particle_steps_per_s'] / 1e6:.2f} M"),
        ("other processes [cores]", lambda r: "?" if r["other_cores"] is None else
         f"{r['other_cores']:.2f}"),
        ("peak bytes/particle", lambda r: "-" if r["peak_bytes_per_particle"] is None else
         f"{r['peak_bytes_per_particle']:.0f}"),
        ("median dt [ms]", lambda r: f"{1e3 * r['dt_median']:.2f}"),
        ("bin ms/step", lambda r: _ms(r["stages_median_s"]["bin"])),
        ("pair pass ms/step", lambda r: _ms(r["stages_median_s"]["pair_pass"])),
        ("boundaries ms/step", lambda r: _ms(r["stages_median_s"]["boundaries"])),
        ("pair pass ns/particle", lambda r: "-" if not r["stages_median_s"]["pair_pass"] else
         f"{1e9 * r['stages_median_s']['pair_pass'] / r['particles']:.0f}"),
    ]
    print()
    print(f"{'':28}" + "".join(f"{n:>{w}}" for n in names))
    for label, fmt in rows:
        print(f"{label:28}" + "".join(f"{fmt(r):>{w}}" for r in results))
    s_all = spread([r["particle_steps_per_s"] for r in results])
    s_idle = spread([r["uncontended_particle_steps_per_s"] for r in results])
    print()
    if s_all is not None:
        print(f"spread of particle-steps/s (max/min): {s_all:.2f} "
              f"({'within' if s_all <= SPREAD_TARGET else 'NOT within'} the 25 % target); "
              f"uncontended medians: {'-' if s_idle is None else f'{s_idle:.2f}'}")
    codes = sorted({c for r in results for c in r["code"]})
    print(f"code measured: {', '.join(codes)}"
          + ("  <-- the sources changed between cases" if len(codes) > 1 else ""))


def _ms(v) -> str:
    return "-" if v is None else f"{1e3 * v:.1f}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", default=DEFAULT_CASES,
                    help=f"comma list of sizes (100k, 300k: scaled fig9a), 1M (fig9a) and "
                         f"fig11 (default {DEFAULT_CASES})")
    ap.add_argument("--steps", type=int, default=5, help="measured steps per case (default 5)")
    ap.add_argument("--warmup", type=int, default=2,
                    help="unmeasured steps before measuring (at least; default 2)")
    ap.add_argument("--threads", type=int, default=2, help="numba threads (default 2)")
    ap.add_argument("--scene-emission", action="store_true",
                    help="keep each scene's own explosion count; measure after --flames-first "
                         "flames (default: emission and flame share in proportion to size)")
    ap.add_argument("--flames-first", type=int, default=3000,
                    help="with --scene-emission: flames before measuring (default 3000)")
    ap.add_argument("--max-preroll", type=int, default=400,
                    help="give up advancing after this many steps (default 400)")
    ap.add_argument("--wait-idle", type=float, default=0.0, metavar="SECONDS",
                    help="wait up to this long for an idle machine before each case's steps")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=TOML",
                    help="extra scene override for every case")
    ap.add_argument("--json", metavar="PATH", help="also write the figures as JSON")
    args = ap.parse_args(argv)

    specs = [case_spec(c.strip(), args.scene_emission) for c in args.cases.split(",")
             if c.strip()]
    results = []
    machine = harness.print_header(f"scaling: cases {args.cases}, {args.steps} steps each")
    for spec in specs:
        print(f"{spec['name']}: {spec['scene']} {' '.join(spec['overrides'])} "
              f"(~{spec['particles']:,} particles), {args.steps} steps ...", flush=True)
        r = run_case(spec, args)
        print(f"    {r['particles']:,.0f} particles, {r['flames'][0]:,}-{r['flames'][1]:,} "
              f"flames, {r['median_s_per_step']:.3f} s/step, "
              f"{r['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s, "
              f"{r['peak_bytes_per_particle']:.0f} B/particle peak "
              f"({r['preroll_steps']} steps before measuring, {r['wall_s']:.0f} s)", flush=True)
        results.append(r)
    print_table(results)
    harness.print_footer(machine)
    harness.write_json(args.json, {
        "machine": machine, "args": vars(args), "cases": results,
        "spread": spread([r["particle_steps_per_s"] for r in results]),
        "spread_uncontended": spread([r["uncontended_particle_steps_per_s"] for r in results]),
        "spread_target": SPREAD_TARGET})
    return 0


if __name__ == "__main__":
    sys.exit(main())
