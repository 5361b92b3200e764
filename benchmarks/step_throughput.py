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
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PAPER = {
    "source": "paper Table 1, Fig. 9(a) upwind, 4-core Core i7 3.5 GHz, OpenMP",
    "seconds_per_step": 1.187,
    "particles": 964_549,
    "particle_steps_per_s_range": [0.8e6, 1.05e6],
}
TARGET_PARTICLE_STEPS_PER_S = 1.5e6
OTHER = "other"  # the step minus its stages: the step record (census) and Python glue
IDLE_OTHER_CORES = 0.25  # a step counts as uncontended below this much CPU used by others

# Top-level stages in the order `Simulation.step` runs them, and the sub-stages timed inside
# them (a sub-stage's time is also part of its parent's).
STAGES = ["emit", "radii", "bin", "pair_pass", "particle_terms", "dt_limits", "clip_to_frame",
          "integrate", "complete_inflow", "boundaries"]
SUBSTAGES = {
    "bin": ["bin.cell_keys", "bin.counting_sort", "bin.permute"],
    "pair_pass": ["pair_pass.kernel"],
    "dt_limits": ["dt_limits.maxima_kernel"],
    "boundaries": [],  # filled per rule at run time: boundaries.<rule>, boundaries.finish
}


# ----------------------------------------------------------------------------- memory
def _status_kb(field: str) -> int | None:
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(field + ":"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def rss_bytes() -> int:
    kb = _status_kb("VmRSS")
    return kb * 1024 if kb is not None else maxrss_bytes()


def maxrss_bytes() -> int:
    # Linux reports ru_maxrss in KiB
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def system_busy_s() -> float | None:
    """CPU seconds all processes of the machine have been busy (from /proc/stat)."""
    try:
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    # user nice system idle iowait irq softirq steal ...
    busy = v[0] + v[1] + v[2] + v[5] + v[6] + (v[7] if len(v) > 7 else 0)
    return busy / os.sysconf("SC_CLK_TCK")


def reset_peak() -> bool:
    """Reset the peak RSS (VmHWM and ru_maxrss) to the current RSS (Linux >= 4.0)."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


# ----------------------------------------------------------------------------- stage timers
class StageTimer:
    """Accumulates wall time per key for the current step."""

    def __init__(self):
        self.current: dict[str, float] = {}
        self.cpu: dict[str, float] = {}
        self.missing: list[str] = []

    def reset(self):
        self.current = {}
        self.cpu = {}

    def wrap(self, key, fn):
        perf, cpu = time.perf_counter, time.process_time

        def timed(*a, **kw):
            c0 = cpu()
            t0 = perf()
            try:
                return fn(*a, **kw)
            finally:
                t1 = perf()
                c1 = cpu()
                d = self.current
                d[key] = d.get(key, 0.0) + (t1 - t0)
                d = self.cpu
                d[key] = d.get(key, 0.0) + (c1 - c0)

        timed.__wrapped__ = fn
        return timed

    def patch(self, obj, name, key):
        fn = getattr(obj, name, None)
        if fn is None:
            self.missing.append(f"{key} ({getattr(obj, '__name__', obj)}.{name} not found)")
            return
        setattr(obj, name, self.wrap(key, fn))


def instrument(sim, timer: StageTimer, patch_globals: bool = True) -> list[str]:
    """Wrap what `Simulation.step` calls with timers; returns the boundary sub-stage keys.

    Module- and class-level functions are wrapped once per process (`patch_globals`); the
    methods and boundary rules of `sim` are wrapped on the instance."""
    import kazakami.boundaries.base as bbase
    import kazakami.neighbors as nb
    import kazakami.particles as kp
    import kazakami.physics.pair_pass as pp
    import kazakami.simulation as ks
    import kazakami.timestep as ts

    # top level: module globals looked up by Simulation.step, and its helper methods
    g = timer.patch if patch_globals else (lambda *a: None)
    timer.patch(sim, "_emit", "emit")
    timer.patch(sim, "_update_radii", "radii")
    g(ks, "bin_particles", "bin")
    g(ks, "pair_pass", "pair_pass")
    timer.patch(sim, "_particle_terms", "particle_terms")
    g(ks, "step_limits", "dt_limits")
    g(ks, "clip_to_frame", "clip_to_frame")
    g(ks, "integrate", "integrate")
    g(ks, "complete_inflow", "complete_inflow")
    timer.patch(sim, "_apply_boundaries", "boundaries")
    # inside the stages
    g(nb, "_cell_keys", "bin.cell_keys")
    g(nb, "counting_sort", "bin.counting_sort")
    g(kp.Particles, "permute", "bin.permute")
    g(pp, "_pair_pass", "pair_pass.kernel")
    g(ts, "_maxima", "dt_limits.maxima_kernel")
    # the step record's counts, v_max and energy (one pass, if the package has it)
    g(kp.Particles, "census", "census")
    keys = []
    for i, rule in enumerate(getattr(sim, "rules", [])):
        key = f"boundaries.{getattr(rule, 'name', type(rule).__name__)}"
        if key in keys:
            key = f"{key}#{i}"
        timer.patch(rule, "apply", key)
        keys.append(key)
    g(bbase.StepContext, "finish", "boundaries.finish(remove)")
    keys.append("boundaries.finish(remove)")
    if hasattr(bbase, "near_faces"):  # the shell of rows near the faces, shared by the rules
        g(bbase, "near_faces", "boundaries.near_faces")
        keys.append("boundaries.near_faces")
    try:
        import kazakami.boundaries.upwind_inflow as up

        g(up, "accept", "boundaries.upwind.accept_kernel")
        keys.append("boundaries.upwind.accept_kernel")
    except ImportError:
        pass
    return keys


# ----------------------------------------------------------------------------- neighbour stats
def neighbour_stats(sim) -> dict:
    """Candidates examined vs neighbours found by the pair pass's cell loops, on the current
    state (re-binned here; not part of any timing)."""
    import math

    import numpy as np
    from numba import njit, prange

    from kazakami.neighbors import bin_particles, cell_coord
    from kazakami.particles import FLAME, WALL
    from kazakami.simulation import SMALL_RADIUS_FACTOR

    @njit(parallel=True)
    def count(pos, radius, kind, pending, n, origin, h, dims, start, H, cdims, cstart,
              r_small_max, r_large_max, has_large, out):
        for i in prange(n):
            if kind[i] == WALL or pending[i]:
                continue
            ri = radius[i]
            cand_f = 0
            cand_c = 0
            nb = 0
            ranges = 0
            grids = 2 if has_large else 1
            for g in range(grids):
                if g == 0:
                    gh, gd, gs = h, dims, start
                    reach = int(math.ceil((ri + r_small_max) / h))
                else:
                    gh, gd, gs = H, cdims, cstart
                    reach = int(math.ceil((ri + r_large_max) / H))
                cx = cell_coord(pos[i, 0], origin[0], gh, gd[0])
                cy = cell_coord(pos[i, 1], origin[1], gh, gd[1])
                cz = cell_coord(pos[i, 2], origin[2], gh, gd[2])
                for ax in range(max(cx - reach, 0), min(cx + reach, gd[0] - 1) + 1):
                    for ay in range(max(cy - reach, 0), min(cy + reach, gd[1] - 1) + 1):
                        row = (ax * gd[1] + ay) * gd[2]
                        c0 = row + max(cz - reach, 0)
                        c1 = row + min(cz + reach, gd[2] - 1)
                        ranges += 1
                        for j in range(gs[c0], gs[c1 + 1]):
                            if j == i:
                                continue
                            if g == 0:
                                cand_f += 1
                            else:
                                cand_c += 1
                            dx = pos[i, 0] - pos[j, 0]
                            dy = pos[i, 1] - pos[j, 1]
                            dz = pos[i, 2] - pos[j, 2]
                            R = ri + radius[j]
                            if dx * dx + dy * dy + dz * dz < R * R:
                                nb += 1
            out[i, 0] = cand_f
            out[i, 1] = cand_c
            out[i, 2] = nb
            out[i, 3] = ranges

    p = sim.particles
    grid = bin_particles(p, sim.box, SMALL_RADIUS_FACTOR * sim.r_air)
    n = p.n
    out = np.zeros((n, 4), np.int64)
    count(p.position, p.radius, p.kind, p.pending, n, grid.origin, grid.h, grid.dims,
          grid.start, grid.H, grid.cdims, grid.cstart, grid.r_small_max, grid.r_large_max,
          grid.has_large, out)
    res = {"fine_cell": grid.h, "coarse_cell": grid.H, "r_air": sim.r_air,
           "r_small_max": grid.r_small_max, "r_large_max": grid.r_large_max,
           "n_large": int(grid.cstart[-1] - grid.cstart[0]), "has_large": grid.has_large}
    active = (p.kind != WALL) & ~p.pending
    for label, sel in (("fluid", active), ("air", active & (p.kind != FLAME)),
                       ("flame", active & (p.kind == FLAME))):
        k = int(sel.sum())
        if k == 0:
            continue
        o = out[sel]
        cand = o[:, 0] + o[:, 1]
        res[label] = {
            "count": k,
            "candidates_per_particle": float(cand.mean()),
            "coarse_grid_candidates_per_particle": float(o[:, 1].mean()),
            "neighbours_per_particle": float(o[:, 2].mean()),
            "hit_rate": float(o[:, 2].sum() / max(cand.sum(), 1)),
            "row_ranges_per_particle": float(o[:, 3].mean()),
        }
    return res


# ----------------------------------------------------------------------------- workers
def _threads_info():
    import numba

    try:
        layer = numba.threading_layer()
    except ValueError:
        layer = "not initialised"
    return {"numba_num_threads_config": int(numba.config.NUMBA_NUM_THREADS),
            "numba_threads_used": int(numba.get_num_threads()), "threading_layer": layer}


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
            "cache_index_files": n_index, **_threads_info()}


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
        b0 = system_busy_s()
        c0 = time.process_time()
        t = time.perf_counter()
        rec = sim.step()
        wall = time.perf_counter() - t
        cpu = time.process_time() - c0
        b1 = system_busy_s()
        # cores' worth of CPU used by everything else on the machine during the step
        others = None if b0 is None else max(0.0, (b1 - b0) - cpu) / wall
        return rec, wall, {"wall": dict(timer.current), "cpu": dict(timer.cpu),
                           "step_cpu_s": cpu, "other_cores": others}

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
            rec, wall, _ = self.one_step()
            self.pre.append({"wall_s": wall, "n": int(sim.particles.n), "n_flame": c["n_flame"],
                             "dt": rec.dt})
        self.preroll_s = time.perf_counter() - t0

    def measure_one(self) -> None:
        sim = self.sim
        rec, wall, stages = self.one_step()
        c = sim.counts()
        n = int(sim.particles.n)
        self.steps.append({
            "wall_s": wall, "n": n, **c, "time": rec.time, "dt": rec.dt,
            "dt_limit": rec.dt_limit, "particle_steps_per_s": n / wall,
            "stages": stages["wall"], "stages_cpu": stages["cpu"],
            "cpu_s": stages["step_cpu_s"], "other_cores": stages["other_cores"],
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
            "steps": self.steps, "stage_order": STAGES, "boundary_keys": self.boundary_keys,
            "not_instrumented": self.timer.missing,
            "n_max": max([self.n_initial] + [s["n"] for s in self.steps + self.pre]),
            "particle_arrays_bytes": (sum(a.nbytes for a in p._data.values())
                                      if hasattr(p, "_data") else None),
            "particle_capacity": int(getattr(p, "capacity", 0)),
            "pair_result_bytes": sum(getattr(pair, k).nbytes for k in
                                     ("acc", "tdot", "density", "stiffness", "u_avg")
                                     if hasattr(pair, k)),
            "neighbours": neighbour_stats(sim) if self.args.diagnose else None,
            "code": code_fingerprint(),
            **_threads_info(),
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
    t0 = time.perf_counter()
    others = wait_for_idle(args.wait_idle) if args.wait_idle > 0 else None
    return {"waited_for_idle_s": time.perf_counter() - t0, "other_cores_at_start": others}


def worker_steps(args) -> dict:
    """One case (quiet / emission) of the scene, alone in this process: build, advance,
    measure steps and memory."""
    setup = _worker_setup(args)
    gc.collect()
    base_rss = rss_bytes()
    base_maxrss = maxrss_bytes()
    peak_reset = reset_peak()
    c = _Case(args, args.case, StageTimer())
    build_peak = maxrss_bytes()
    c.preroll()
    waited = _wait(args)
    for _ in range(args.steps):
        c.measure_one()
    peak = maxrss_bytes()
    end_rss = rss_bytes()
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


# ----------------------------------------------------------------------------- parent
def wait_for_idle(max_wait: float, window: float = 2.0) -> float | None:
    """Wait (up to `max_wait` s) until other processes use < IDLE_OTHER_CORES cores over a
    `window`; returns the last measured load of others, in cores."""
    t_start = time.monotonic()
    last_note = t_start
    while True:
        b0, c0 = system_busy_s(), time.process_time()
        if b0 is None:
            return None
        time.sleep(window)
        others = max(0.0, (system_busy_s() - b0) - (time.process_time() - c0)) / window
        now = time.monotonic()
        if others < IDLE_OTHER_CORES or now - t_start >= max_wait:
            if now - t_start > 1.5 * window:
                print(f"    waited {now - t_start:.0f} s for an idle machine (others now "
                      f"{others:.2f} cores)", flush=True)
            return others
        if now - last_note > 30:
            print(f"    waiting: other processes use {others:.2f} cores", flush=True)
            last_note = now


def _run_worker(argv: list[str], env: dict | None = None, timeout: float = 3600) -> dict:
    with tempfile.NamedTemporaryFile("r", suffix=".json", delete=False) as f:
        out = f.name
    try:
        cmd = [sys.executable, os.path.abspath(__file__), *argv, "--_out", out]
        proc = subprocess.run(cmd, env=env, timeout=timeout, check=False)
        if proc.returncode != 0:
            raise RuntimeError(f"worker {' '.join(argv)} failed with exit status "
                               f"{proc.returncode}")
        with open(out) as f:
            return json.load(f)
    finally:
        os.unlink(out)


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


def code_fingerprint() -> dict:
    """The commit and a hash of the sources a step uses (the package changes under us;
    rendering and the settle, unused with `settle = "none"`, are left out)."""
    import hashlib

    import kazakami

    src = Path(kazakami.__file__).resolve().parent
    h = hashlib.sha1()
    for f in sorted(src.rglob("*.py")):
        if {"render", "settle"} & set(f.relative_to(src).parts):  # not used by a step
            continue
        h.update(str(f.relative_to(src)).encode())
        h.update(f.read_bytes())
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=src,
                             capture_output=True, text=True, check=False).stdout.strip()
    except OSError:
        rev = ""
    return {"git": rev, "src_sha1": h.hexdigest()[:12]}


def machine_info() -> dict:
    info = {"python": sys.version.split()[0], "platform": platform.platform(),
            "cpu_count": os.cpu_count(), "loadavg_start": list(os.getloadavg())}
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout
        for line in out.splitlines():
            k, _, v = line.partition(":")
            if k.strip() in ("Model name", "CPU(s)", "Thread(s) per core", "CPU MHz",
                             "L3 cache", "L2 cache"):
                info["lscpu " + k.strip()] = v.strip()
    except OSError:
        pass
    try:
        import numba
        import numpy

        info["numba"] = numba.__version__
        info["numpy"] = numpy.__version__
    except ImportError:
        pass
    try:
        root = Path(__file__).resolve().parents[1]
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root,
                             capture_output=True, text=True, check=False).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "src"], cwd=root,
                               capture_output=True, text=True, check=False).stdout.strip()
        info["git"] = rev + (" (src has uncommitted changes)" if dirty else "")
    except OSError:
        pass
    return info


def _med(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def stage_medians(steps: list[dict], keys: list[str]) -> tuple[dict, dict]:
    """Per stage: median wall seconds per step, and median CPU seconds per wall second."""
    stages, cpu_ratio = {}, {}
    for k in keys:
        vals = [s["stages"].get(k, 0.0) for s in steps]
        if any(vals):
            stages[k] = _med(vals)
            cpu_ratio[k] = _med([s["stages_cpu"].get(k, 0.0) / s["stages"][k] for s in steps
                                 if s["stages"].get(k)])
    rest = [s["wall_s"] - sum(s["stages"].get(k, 0.0) for k in STAGES) for s in steps]
    stages[OTHER] = _med(rest)
    if any(s["stages"].get("census") for s in steps):
        stages[OTHER + ".census"] = stages.pop("census", None)
        stages[OTHER + ".python"] = _med([r - s["stages"].get("census", 0.0)
                                          for r, s in zip(rest, steps)])
    return stages, cpu_ratio


def summarise_case(results: list[dict]) -> dict:
    """Medians over all measured steps of all repeats, plus the per-repeat medians."""
    steps = [s for r in results for s in r["steps"]]
    keys = [*STAGES, "census"]
    for r in results:
        for k in [*SUBSTAGES.get("bin", []), *SUBSTAGES.get("pair_pass", []),
                  *SUBSTAGES.get("dt_limits", []), *r["boundary_keys"]]:
            if k not in keys:
                keys.append(k)
    idle = [s for s in steps if s["other_cores"] is not None
            and s["other_cores"] < IDLE_OTHER_CORES]
    stages, cpu_ratio = stage_medians(steps, keys)
    idle_stages, idle_cpu = stage_medians(idle, keys) if idle else ({}, {})
    mem = [r["memory"] for r in results if r.get("memory")]  # none for interleaved runs
    return {
        "repeats": len(results),
        "steps_measured": len(steps),
        "median_s_per_step": _med([s["wall_s"] for s in steps]),
        "median_particle_steps_per_s": _med([s["particle_steps_per_s"] for s in steps]),
        "best_particle_steps_per_s": max(s["particle_steps_per_s"] for s in steps),
        # steps during which the rest of the machine used less than IDLE_OTHER_CORES cores
        "idle_steps": len(idle),
        "idle_median_s_per_step": _med([s["wall_s"] for s in idle]),
        "idle_median_particle_steps_per_s": _med([s["particle_steps_per_s"] for s in idle]),
        "median_cpu_per_wall": _med([s["cpu_s"] / s["wall_s"] for s in steps]),
        "median_other_cores": _med([s["other_cores"] for s in steps]),
        "per_repeat_median_particle_steps_per_s": [
            _med([s["particle_steps_per_s"] for s in r["steps"]]) for r in results],
        "particles_median": _med([s["n"] for s in steps]),
        "flames_min": min(s["n_flame"] for s in steps),
        "flames_max": max(s["n_flame"] for s in steps),
        "pending_max": max(s["n_pending"] for s in steps),
        "dt_median": _med([s["dt"] for s in steps]),
        "dt_limits": sorted({s["dt_limit"] for s in steps}),
        "stages_median_s": stages,
        "stages_median_cpu_per_wall": cpu_ratio,
        "idle_stages_median_s": idle_stages,
        "idle_stages_median_cpu_per_wall": idle_cpu,
        "build_s": _med([r["build_s"] for r in results]),
        "preroll_steps": [r["preroll_steps"] for r in results],
        "peak_bytes_per_particle": _med([m["peak_bytes_per_particle"] for m in mem]),
        "end_bytes_per_particle": _med([m["end_bytes_per_particle"] for m in mem]),
        "peak_rss_mib": _med([m["peak_rss"] / 2**20 for m in mem]),
        "baseline_rss_mib": _med([m["baseline_rss"] / 2**20 for m in mem]),
        "particle_arrays_bytes_per_particle": _med(
            [r["particle_arrays_bytes"] / r["n_max"] for r in results
             if r.get("particle_arrays_bytes")]),
        "pair_result_bytes_per_particle": _med([r["pair_result_bytes"] / r["n_max"]
                                                for r in results]),
        "not_instrumented": sorted({x for r in results for x in r["not_instrumented"]}),
        "code": sorted({f"{r['code']['git']}/{r['code']['src_sha1']}" for r in results
                        if r.get("code")}),
        "threads": {k: results[0][k] for k in ("numba_num_threads_config",
                                                "numba_threads_used", "threading_layer")},
    }


def _fmt(v, fmt: str) -> str:
    return "-" if v is None else fmt.format(v)


def print_report(report: dict) -> None:
    m = report["machine"]
    print()
    print(f"machine: {m.get('lscpu Model name', '?')}, {m.get('cpu_count')} CPUs, "
          f"python {m['python']}, numba {m.get('numba')}, numpy {m.get('numpy')}, "
          f"git {m.get('git', '?')}")
    print(f"load average at start {m['loadavg_start']}, at end {m.get('loadavg_end')}")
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
    order = []
    for k in [*STAGES, OTHER]:
        if k in keys:
            order.append(k)
        order += [s for s in keys if s.startswith(k + ".")]
    order += [k for k in keys if k not in order]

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
          f"(0.8-1.05 M overall, 4-core i7); target >= {TARGET_PARTICLE_STEPS_PER_S / 1e6:.1f} M")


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
    ap.add_argument("--_worker", choices=["quiet", "emission", "jit", "interleaved", "threads"],
                    help=argparse.SUPPRESS)
    ap.add_argument("--_out", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)

    if args._worker:
        args.case = args._worker
        work = {"jit": worker_jit, "interleaved": worker_interleaved,
                "threads": worker_threads}.get(args._worker, worker_steps)
        result = work(args)
        with open(args._out, "w") as f:
            json.dump(result, f)
        return 0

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
                report["jit"][k] = {key: _med([j[k][key] for j in jits])
                                    if isinstance(jits[0][k][key], (int, float)) else
                                    jits[0][k][key] for key in jits[0][k]}
            report["jit"]["runs"] = len(jits)
        print_report(report)
        if args.json:
            Path(args.json).write_text(json.dumps(report, indent=1))
            print(f"wrote {args.json}")
        return 0

    report = {"machine": machine_info(), "args": {k: v for k, v in vars(args).items()
                                                   if not k.startswith("_")},
              "paper": PAPER, "target_particle_steps_per_s": TARGET_PARTICLE_STEPS_PER_S}
    if not args.no_jit:
        with tempfile.TemporaryDirectory(prefix="kazakami-numba-cache-") as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR": cache}
            print(f"JIT warm-up, cold (empty NUMBA_CACHE_DIR={cache}) ...", flush=True)
            cold = _run_worker(["--_worker", "jit", *_common_argv(args)], env)
            print("JIT warm-up, cached (same cache dir) ...", flush=True)
            cached = _run_worker(["--_worker", "jit", *_common_argv(args)], env)
        report["jit"] = {"scene": args.jit_scene, "particles": cold["particles"],
                         "cold": cold, "cached": cached}
    raw: dict[str, list[dict]] = {}
    cases = [c.strip() for c in args.cases.split(",") if c.strip()]
    for rep in range(args.repeat):
        for case in cases:
            print(f"[{rep + 1}/{args.repeat}] {case}: {args.scene}, {args.steps} steps ...",
                  flush=True)
            r = _run_worker(["--_worker", case, *_common_argv(args)])
            parts = ({f"{case}:{k}": v for k, v in r["interleaved"].items()}
                     if "interleaved" in r else {case: r})
            for name, r in parts.items():
                med = _med([s["wall_s"] for s in r["steps"]])
                oth = _med([s["other_cores"] for s in r["steps"]])
                print(f"    {name}: {r['steps'][-1]['n']:,} particles, "
                      f"{r['steps'][-1]['n_flame']:,} flames, median {med:.3f} s/step "
                      f"({r['preroll_steps']} steps before measuring; other processes "
                      f"{'?' if oth is None else f'{oth:.2f}'} cores)", flush=True)
                raw.setdefault(name, []).append(r)
    report["machine"]["loadavg_end"] = list(os.getloadavg())
    report["cases"] = {c: summarise_case(rs) for c, rs in raw.items()}
    report["raw"] = raw
    print_report(report)
    if args.json:
        text = json.dumps(report, indent=1)
        if args.json == "-":
            print(text)
        else:
            Path(args.json).write_text(text)
            print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
