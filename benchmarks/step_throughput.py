"""Step-throughput benchmark: particle-steps per second, per-stage times, memory, JIT warm-up.

What it measures (docs/performance.md has the figures and how to read them):

- **quiet**: the scene's lattice before any flame exists (every explosion start is moved far
  into the future, so the run is the same lattice with no emission);
- **emission**: the scene as written, advanced until at least `--flames-first` flames exist,
  then measured while the explosion keeps emitting;
- per step: wall time of `Simulation.step()`, particle-steps/s (`live particles / step time`),
  and the time of every stage of the step (emit, radii, bin, pair pass, particle terms, dt,
  integrate, inflow completion, boundaries, and what is left: Python overhead and the
  step record). Stages are timed by wrapping the functions `Simulation.step` calls (nothing in
  the package is edited; the wrappers cost microseconds);
- peak memory: the peak resident set size while building the simulation and stepping, minus
  the resident size after importing numpy/numba/kazakami and compiling every kernel (on a tiny
  scene), divided by the largest particle count;
- JIT warm-up: first `Simulation(...)` + first `step()` on the tiny `demo` scene in a fresh
  subprocess, once with an empty numba cache (cold) and once more with the same cache (cached).

Each case runs in its own subprocess so its peak memory is its own; a third, "interleaved",
runs both simulations in one process and alternates their measured steps, so that a change in
the machine's load hits both alike (the fair quiet/emission comparison). On a shared machine,
every step also records how many cores other processes used meanwhile (from /proc/stat), and
medians are given over all steps and over the uncontended ones (others < 0.25 cores);
`--wait-idle S` waits up to S seconds for a quiet moment before measuring.

    python benchmarks/step_throughput.py                      # fig9a, 10 measured steps
    python benchmarks/step_throughput.py --repeat 2 --wait-idle 240 --json out.json
    python benchmarks/step_throughput.py --merge a.json b.json  # medians over earlier runs
    python benchmarks/step_throughput.py --scene demo --steps 5 --flames-first 200
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import harness
from harness import median
from harness.neighbours import neighbour_stats
from harness.stages import StageTimer, instrument, stage_order, step_stages, summarise_case

PAPER = {
    "source": "paper Table 1, Fig. 9(a) upwind, 4-core Core i7 3.5 GHz, OpenMP",
    "seconds_per_step": 1.187,
    "particles": 964_549,
    "particle_steps_per_s_range": [0.59e6, 1.06e6],  # over Table 1's rows
}
TARGET_PARTICLE_STEPS_PER_S = 1.5e6


def worker_jit(args) -> dict:
    """First Simulation + first step on a tiny scene (NUMBA_CACHE_DIR set by the parent)."""
    t0 = time.perf_counter()
    import numba
    import numpy

    numba.set_num_threads(args.threads)
    from kazakami.scene import load_scene
    from kazakami.simulation import Simulation

    t_import = time.perf_counter() - t0
    t0 = time.perf_counter()
    scene = load_scene(args.jit_scene, overrides=['air.settle="none"'])
    sim = Simulation(scene)
    t_sim = time.perf_counter() - t0
    t0 = time.perf_counter()
    sim.step()
    t_step1 = time.perf_counter() - t0
    t0 = time.perf_counter()
    sim.step()
    t_step2 = time.perf_counter() - t0
    # kernels first needed later in a run (inflow placement), compiled or loaded now
    t0 = time.perf_counter()
    from kazakami.boundaries.exclusion import accept

    accept(numpy.zeros((2, 3)), numpy.full(2, 0.1), numpy.full(2, -1), numpy.ones((3, 3)),
           numpy.arange(3), 2)
    t_lazy = time.perf_counter() - t0
    cache = Path(os.environ.get("NUMBA_CACHE_DIR", ""))
    n_index = len(list(cache.rglob("*.nbi"))) if cache.is_dir() else None
    return {"import_s": t_import, "simulation_init_s": t_sim, "first_step_s": t_step1,
            "second_step_s": t_step2, "first_sim_plus_step_s": t_sim + t_step1,
            "later_kernels_s": t_lazy, "particles": int(sim.particles.n),
            "cache_index_files": n_index, **harness.threads_info()}


def _warm_kernels(args):
    """Compile (or load from the cache) every kernel a step uses, on a tiny scene with flames."""
    import numpy as np

    from kazakami.boundaries.exclusion import accept
    from kazakami.scene import load_scene
    from kazakami.simulation import Simulation

    scene = load_scene(args.jit_scene, overrides=['air.settle="none"',
                                                  "explosion[0].duration=0.05"])
    sim = Simulation(scene)
    for _ in range(3):
        sim.step()
    accept(np.zeros((2, 3)), np.full(2, 0.1), np.full(2, -1), np.ones((3, 3)), np.arange(3), 2)
    del sim
    gc.collect()


def _case_overrides(args, case: str) -> list[str]:
    from kazakami.scene import load_scene

    overrides = ['air.settle="none"', *args.set]
    if case == "quiet":  # same lattice, explosions postponed beyond the run
        base = load_scene(args.scene, overrides=overrides)
        overrides += [f"explosion[{i}].start=1e9" for i in range(len(base.explosion))]
    return overrides


class _Case:
    """One simulation being measured: built, instrumented, advanced, stepped."""

    def __init__(self, args, case: str, timer: StageTimer, patch_globals: bool = True):
        from kazakami.scene import load_scene
        from kazakami.simulation import Simulation

        self.args, self.case, self.timer = args, case, timer
        self.overrides = _case_overrides(args, case)
        t0 = time.perf_counter()
        self.sim = Simulation(load_scene(args.scene, overrides=self.overrides))
        self.build_s = time.perf_counter() - t0
        self.n_initial = int(self.sim.particles.n)
        self.boundary_keys = instrument(self.sim, timer, patch_globals=patch_globals)
        self.pre: list[dict] = []
        self.steps: list[dict] = []
        self.stop_reason = "warmup"
        self.preroll_s = 0.0

    def one_step(self):
        timer, sim = self.timer, self.sim
        timer.reset()
        with harness.stopwatch() as s:
            rec = sim.step()
        return rec, s, {"wall": dict(timer.current), "cpu": dict(timer.cpu)}

    def preroll(self) -> None:
        """Warm-up steps, and for the emission case until enough flames exist."""
        args, sim = self.args, self.sim
        t0 = time.perf_counter()
        while True:
            c = sim.counts()
            enough = self.case != "emission" or c["n_flame"] >= args.flames_first
            if enough and len(self.pre) >= args.warmup:
                break
            if len(self.pre) >= args.max_preroll:
                self.stop_reason = f"max_preroll={args.max_preroll} reached"
                break
            rec, s, _ = self.one_step()
            self.pre.append({"wall_s": s.wall_s, "n": int(sim.particles.n), "n_flame": c["n_flame"],
                             "dt": rec.dt})
        self.preroll_s = time.perf_counter() - t0

    def measure_one(self) -> None:
        sim = self.sim
        rec, s, stages = self.one_step()
        c = sim.counts()
        n = int(sim.particles.n)
        self.steps.append({
            "wall_s": s.wall_s, "n": n, **c, "time": rec.time, "dt": rec.dt,
            "dt_limit": rec.dt_limit, "particle_steps_per_s": n / s.wall_s,
            "stages": stages["wall"], "stages_cpu": stages["cpu"],
            "cpu_s": s.cpu_s, "other_cores": s.other_cores,
            "loadavg_1min": os.getloadavg()[0],
        })

    def result(self) -> dict:
        sim = self.sim
        p = sim.particles
        pair = sim.pair
        return {
            "case": self.case, "scene": self.args.scene, "overrides": self.overrides,
            "build_s": self.build_s, "n_initial": self.n_initial,
            "preroll_steps": len(self.pre), "preroll_s": self.preroll_s,
            "preroll_stop": self.stop_reason, "preroll": self.pre,
            "steps": self.steps, "stage_order": step_stages(), "boundary_keys": self.boundary_keys,
            "not_instrumented": self.timer.missing,
            "n_max": max([self.n_initial] + [s["n"] for s in self.steps + self.pre]),
            "particle_arrays_bytes": (sum(a.nbytes for a in p._data.values())
                                      if hasattr(p, "_data") else None),
            "particle_capacity": int(getattr(p, "capacity", 0)),
            "pair_result_bytes": sum(getattr(pair, k).nbytes for k in
                                     ("acc", "tdot", "density", "stiffness", "u_avg")
                                     if hasattr(pair, k)),
            "neighbours": neighbour_stats(sim) if self.args.diagnose else None,
            "code": harness.code_fingerprint(),
            **harness.threads_info(),
        }


def _worker_setup(args) -> dict:
    t0 = time.perf_counter()
    import numba

    numba.set_num_threads(args.threads)
    import kazakami.simulation  # noqa: F401

    t_import = time.perf_counter() - t0
    t0 = time.perf_counter()
    _warm_kernels(args)
    return {"import_s": t_import, "warm_kernels_s": time.perf_counter() - t0}


def _wait(args) -> dict:
    """The machine is shared: wait for a quiet moment right before the measured steps (the
    emission preroll takes long enough to lose one found before it)."""
    if args.wait_idle <= 0:
        return {"waited_for_idle_s": 0.0, "other_cores_at_start": None}
    w = harness.wait_for_idle(args.wait_idle)
    return {"waited_for_idle_s": w.waited_s, "other_cores_at_start": w.other_cores}


def worker_steps(args) -> dict:
    """One case (quiet / emission) of the scene, alone in this process: build, advance,
    measure steps and memory."""
    setup = _worker_setup(args)
    gc.collect()
    base_rss = harness.rss_bytes()
    base_maxrss = harness.peak_rss_bytes()
    peak_reset = harness.reset_peak()
    c = _Case(args, args.case, StageTimer())
    build_peak = harness.peak_rss_bytes()
    c.preroll()
    waited = _wait(args)
    for _ in range(args.steps):
        c.measure_one()
    peak = harness.peak_rss_bytes()
    end_rss = harness.rss_bytes()
    res = c.result()
    n_max = res["n_max"]
    res.update(setup)
    res.update(waited)
    res["memory"] = {
        "baseline_rss": base_rss, "baseline_maxrss": base_maxrss,
        "peak_reset": peak_reset, "peak_rss": peak, "build_peak_rss": build_peak,
        "end_rss": end_rss, "n_max": n_max,
        "peak_bytes_per_particle": (peak - base_rss) / n_max if peak_reset
        else (peak - base_maxrss) / n_max,
        "end_bytes_per_particle": (end_rss - base_rss) / n_max,
        "particle_arrays_bytes": res["particle_arrays_bytes"],
        "particle_capacity": res["particle_capacity"],
        "pair_result_bytes": res["pair_result_bytes"],
    }
    return res


def _both_cases(args):
    """(setup, [quiet, emission], waited): both cases built in this process and advanced to
    their measured steps, sharing one stage timer."""
    setup = _worker_setup(args)
    timer = StageTimer()
    cases = [_Case(args, "quiet", timer, patch_globals=True),
             _Case(args, "emission", timer, patch_globals=False)]
    for c in cases:
        c.preroll()
    return setup, cases, _wait(args)


def worker_interleaved(args) -> dict:
    """Both cases in one process, their measured steps alternating (quiet, emission, quiet,
    ...), so that slow drifts in the machine's load hit both alike: the fair way to compare
    them on a shared machine. No memory figures (two simulations live at once)."""
    setup, cases, waited = _both_cases(args)
    for _ in range(args.steps):
        for c in cases:
            c.measure_one()
    out = {}
    for c in cases:
        r = c.result()
        r.update(setup)
        r.update(waited)
        r["memory"] = None
        out[c.case] = r
    return {"interleaved": out}


def worker_threads(args) -> dict:
    """Thread scaling: both cases in one process, each measured step run alternately on one
    numba thread and on `--threads` threads (`numba.set_num_threads` between steps)."""
    import numba

    setup, cases, waited = _both_cases(args)
    counts = sorted({1, args.threads})
    steps = {(c.case, t): [] for c in cases for t in counts}
    for _ in range(args.steps):
        for t in counts:
            numba.set_num_threads(t)
            for c in cases:
                c.steps = steps[(c.case, t)]
                c.measure_one()
    numba.set_num_threads(args.threads)
    out = {}
    for (case, t), st in steps.items():
        c = next(c for c in cases if c.case == case)
        c.steps = st
        r = c.result()
        r.update(setup)
        r.update(waited)
        r["memory"] = None
        r["numba_threads_used"] = t
        out[f"{t}thr:{case}"] = r
    return {"interleaved": out}


def _common_argv(args) -> list[str]:
    argv = ["--scene", args.scene, "--threads", str(args.threads), "--jit-scene", args.jit_scene,
            "--steps", str(args.steps), "--warmup", str(args.warmup),
            "--flames-first", str(args.flames_first), "--max-preroll", str(args.max_preroll),
            "--wait-idle", str(args.wait_idle)]
    for s in args.set:
        argv += ["--set", s]
    if not args.diagnose:
        argv.append("--no-diagnose")
    return argv


def _fmt(v, fmt: str) -> str:
    return "-" if v is None else fmt.format(v)


def print_report(report: dict) -> None:
    print()
    cases = report["cases"]
    for name, c in cases.items():
        t = c["threads"]
        print(f"threads ({name}): numba.get_num_threads()={t['numba_threads_used']}, "
              f"NUMBA_NUM_THREADS={t['numba_num_threads_config']}, "
              f"layer={t['threading_layer']}")
        break
    print()
    names = list(cases)
    w = 22
    rows = [
        ("particles (median)", lambda c: f"{c['particles_median']:,.0f}"),
        ("flames during steps", lambda c: f"{c['flames_min']:,}-{c['flames_max']:,}"),
        ("steps measured", lambda c: f"{c['steps_measured']}"),
        ("median s/step", lambda c: f"{c['median_s_per_step']:.3f}"),
        ("particle-steps/s", lambda c: f"{c['median_particle_steps_per_s'] / 1e6:.2f} M"),
        ("  per repeat (min-max)", lambda c: "{:.2f}-{:.2f}".format(
            min(c["per_repeat_median_particle_steps_per_s"]) / 1e6,
            max(c["per_repeat_median_particle_steps_per_s"]) / 1e6)),
        ("  best step", lambda c: f"{c['best_particle_steps_per_s'] / 1e6:.2f} M"),
        ("  uncontended steps: count", lambda c: f"{c['idle_steps']}"),
        ("  uncontended: median s/step", lambda c: "-" if not c["idle_steps"]
         else f"{c['idle_median_s_per_step']:.3f}"),
        ("  uncontended: particle-steps/s", lambda c: "-" if not c["idle_steps"]
         else f"{c['idle_median_particle_steps_per_s'] / 1e6:.2f} M"),
        ("CPU s per wall s (ours)", lambda c: f"{c['median_cpu_per_wall']:.2f}"),
        ("other processes [cores]", lambda c: "?" if c["median_other_cores"] is None
         else f"{c['median_other_cores']:.2f}"),
        ("median dt [s]", lambda c: f"{c['dt_median']:.2e}"),
        ("build Simulation [s]", lambda c: f"{c['build_s']:.2f}"),
        ("peak bytes/particle", lambda c: _fmt(c["peak_bytes_per_particle"], "{:.0f}")),
        ("resident bytes/particle", lambda c: _fmt(c["end_bytes_per_particle"], "{:.0f}")),
        ("  particle arrays B/p", lambda c: _fmt(c["particle_arrays_bytes_per_particle"],
                                                 "{:.0f}")),
        ("  pair results B/p", lambda c: _fmt(c["pair_result_bytes_per_particle"], "{:.0f}")),
    ]
    print(f"{'':34}" + "".join(f"{n:>{w}}" for n in names))
    for label, fmt in rows:
        print(f"{label:34}" + "".join(f"{fmt(cases[n]):>{w}}" for n in names))
    print()
    print("stage times: median per step over all measured steps ('all') and over the "
          "uncontended ones ('idle')")
    print(f"{'':34}" + "".join(f"{n:^30}" for n in names))
    print(f"{'stage':34}" + "".join(f"{'all ms':>9}{'%':>6}{'idle ms':>9}{'%':>6}"
                                    for n in names))
    keys = []
    for c in cases.values():
        for k in c["stages_median_s"]:
            if k not in keys:
                keys.append(k)
    order = stage_order(keys)

    def cell(v, total, width=9):
        if v is None or total is None:
            return f"{'-':>{width}}{'':>6}"
        return f"{v * 1e3:>{width}.1f}{100 * v / total:>5.1f}%"

    for k in order:
        label = ("  " + k) if "." in k else k
        cells = ""
        for n in names:
            c = cases[n]
            v = c["stages_median_s"].get(k)
            vi = c["idle_stages_median_s"].get(k)
            cells += cell(v, c["median_s_per_step"]) + cell(vi, c["idle_median_s_per_step"])
        print(f"{label:34}" + cells)
    codes = sorted({x for c in cases.values() for x in c.get("code", [])})
    print(f"code measured (commit/source hash): {', '.join(codes)}"
          + ("  <-- the sources changed between cases: do not compare them" if len(codes) > 1
             else ""))
    for n in names:
        if cases[n]["not_instrumented"]:
            print(f"not instrumented ({n}): {cases[n]['not_instrumented']}")
    jit = report.get("jit")
    if jit:
        print()
        print(f"JIT warm-up on '{jit['scene']}' ({jit['particles']:,} particles): "
              "first Simulation(...) + first step()"
              + (f", median of {jit['runs']} runs" if jit.get("runs") else ""))
        for k in ("cold", "cached"):
            r = jit[k]
            print(f"  {k:7} {r['first_sim_plus_step_s']:7.2f} s  (init {r['simulation_init_s']:.2f}"
                  f" + step {r['first_step_s']:.2f}; 2nd step {r['second_step_s']:.3f}; "
                  f"import {r['import_s']:.2f}; inflow kernels later {r['later_kernels_s']:.2f})")
    for name, raws in report.get("raw", {}).items():
        d = raws[-1].get("neighbours")
        if not d:
            continue
        print()
        print(f"neighbour search ({name}, end state): fine cell {d['fine_cell']:.3f}, coarse "
              f"cell {d['coarse_cell']:.3f}, r_air {d['r_air']:.3f}, large particles "
              f"{d['n_large']:,}")
        for label in ("air", "flame"):
            if label in d:
                s = d[label]
                print(f"  {label:6} candidates/particle {s['candidates_per_particle']:6.1f} "
                      f"(coarse grid {s['coarse_grid_candidates_per_particle']:5.1f}), "
                      f"neighbours {s['neighbours_per_particle']:5.1f}, hit rate "
                      f"{100 * s['hit_rate']:4.1f}%, row ranges {s['row_ranges_per_particle']:.1f}")
    print()
    p = PAPER
    print(f"paper: {p['seconds_per_step']} s/step for {p['particles']:,} particles = "
          f"{p['particles'] / p['seconds_per_step'] / 1e6:.2f} M particle-steps/s "
          f"(0.59-1.06 M over Table 1, 4-core i7); "
          f"target >= {TARGET_PARTICLE_STEPS_PER_S / 1e6:.1f} M")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default="fig9a", help="scene to measure (default fig9a)")
    ap.add_argument("--steps", type=int, default=10, help="measured steps per case (default 10)")
    ap.add_argument("--warmup", type=int, default=2,
                    help="unmeasured steps before measuring (at least; default 2)")
    ap.add_argument("--flames-first", type=int, default=3000,
                    help="emission case: advance until this many flames exist (default 3000)")
    ap.add_argument("--max-preroll", type=int, default=400,
                    help="give up advancing after this many steps (default 400)")
    ap.add_argument("--cases", default="quiet,emission,interleaved",
                    help="comma list of quiet, emission (each alone in a process: throughput "
                         "and memory) and interleaved (both in one process, steps alternating: "
                         "the fair comparison on a shared machine); default these three. "
                         "Also: threads (steps alternating between 1 and --threads numba "
                         "threads, for the scaling of each stage)")
    ap.add_argument("--threads", type=int, default=2, help="numba threads (default 2)")
    ap.add_argument("--repeat", type=int, default=1,
                    help="run every case this many times (fresh subprocess each)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=TOML",
                    help="scene override for every case, e.g. --set 'explosion[0].duration=0.5'")
    ap.add_argument("--wait-idle", type=float, default=0.0, metavar="SECONDS",
                    help="before the measured steps of each case, wait up to this long for "
                         "the rest of the machine to go idle (default 0: do not wait)")
    ap.add_argument("--no-jit", action="store_true", help="skip the cold/cached warm-up runs")
    ap.add_argument("--jit-scene", default="demo", help="tiny scene for the warm-up (demo)")
    ap.add_argument("--no-diagnose", dest="diagnose", action="store_false",
                    help="skip the neighbour-candidate statistics")
    ap.add_argument("--json", metavar="PATH", help="also write everything as JSON ('-': stdout)")
    ap.add_argument("--merge", nargs="+", metavar="JSON",
                    help="do not run: summarise earlier --json outputs together (medians over "
                         "all their steps)")
    harness.add_worker_flags(ap, ["quiet", "emission", "jit", "interleaved", "threads"])
    args = ap.parse_args(argv)

    if args._worker:
        args.case = args._worker
        return harness.serve_worker(args, {"jit": worker_jit, "interleaved": worker_interleaved,
                                           "threads": worker_threads}.get(args._worker,
                                                                          worker_steps))

    if args.merge:
        runs = [json.loads(Path(f).read_text()) for f in args.merge]
        report = dict(runs[0])
        report["merged_from"] = list(args.merge)
        report["machine"]["loadavg_start"] = [r["machine"]["loadavg_start"] for r in runs]
        report["machine"]["loadavg_end"] = [r["machine"]["loadavg_end"] for r in runs]
        raw: dict[str, list[dict]] = {}
        for r in runs:
            for case, rs in r["raw"].items():
                raw.setdefault(case, []).extend(rs)
        report["raw"] = raw
        report["cases"] = {c: summarise_case(rs) for c, rs in raw.items()}
        jits = [r["jit"] for r in runs if r.get("jit")]
        if jits:
            report["jit"] = dict(jits[0])
            for k in ("cold", "cached"):
                report["jit"][k] = {key: median([j[k][key] for j in jits])
                                    if isinstance(jits[0][k][key], (int, float)) else
                                    jits[0][k][key] for key in jits[0][k]}
            report["jit"]["runs"] = len(jits)
        m = report["machine"]
        print(f"{len(runs)} runs merged; {harness.machine_line(m)}")
        print(f"load average at start {m['loadavg_start']}, at end {m.get('loadavg_end')}")
        print_report(report)
        harness.write_json(args.json, report)
        return 0

    machine = harness.print_header(f"step throughput: {args.scene}, cases {args.cases}")
    report = {"machine": machine, "args": {k: v for k, v in vars(args).items()
                                                   if not k.startswith("_")},
              "paper": PAPER, "target_particle_steps_per_s": TARGET_PARTICLE_STEPS_PER_S}
    if not args.no_jit:
        with tempfile.TemporaryDirectory(prefix="kazakami-numba-cache-") as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR": cache}
            print(f"JIT warm-up, cold (empty NUMBA_CACHE_DIR={cache}) ...", flush=True)
            cold = harness.run_worker(__file__, ["--_worker", "jit", *_common_argv(args)], env)
            print("JIT warm-up, cached (same cache dir) ...", flush=True)
            cached = harness.run_worker(__file__, ["--_worker", "jit", *_common_argv(args)],
                                        env)
        report["jit"] = {"scene": args.jit_scene, "particles": cold["particles"],
                         "cold": cold, "cached": cached}
    raw: dict[str, list[dict]] = {}
    cases = [c.strip() for c in args.cases.split(",") if c.strip()]
    for rep in range(args.repeat):
        for case in cases:
            print(f"[{rep + 1}/{args.repeat}] {case}: {args.scene}, {args.steps} steps ...",
                  flush=True)
            r = harness.run_worker(__file__, ["--_worker", case, *_common_argv(args)])
            parts = ({f"{case}:{k}": v for k, v in r["interleaved"].items()}
                     if "interleaved" in r else {case: r})
            for name, r in parts.items():
                med = median([s["wall_s"] for s in r["steps"]])
                oth = median([s["other_cores"] for s in r["steps"]])
                print(f"    {name}: {r['steps'][-1]['n']:,} particles, "
                      f"{r['steps'][-1]['n_flame']:,} flames, median {med:.3f} s/step "
                      f"({r['preroll_steps']} steps before measuring; other processes "
                      f"{'?' if oth is None else f'{oth:.2f}'} cores)", flush=True)
                raw.setdefault(name, []).append(r)
    report["cases"] = {c: summarise_case(rs) for c, rs in raw.items()}
    report["raw"] = raw
    print_report(report)
    harness.print_footer(machine)
    harness.write_json(args.json, report)
    return 0


if __name__ == "__main__":
    sys.exit(main())

