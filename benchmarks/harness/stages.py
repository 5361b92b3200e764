"""Where the time of `Simulation.step()` goes: wall and CPU time per stage. The stages are
`Simulation.STAGES`, timed through the simulation's `clock`; the sub-stages inside them are timed
by wrapping the functions they call (nothing in the package is edited; the wrappers cost
microseconds). Used by `step_throughput.py` and `full_run.py`."""

from __future__ import annotations

import time

from .load import IDLE_OTHER_CORES
from .timing import median

OTHER = "other"  # the step minus its stages: the step record (census) and Python glue


def step_stages() -> list[str]:
    """The top-level stages in the order `Simulation.step` runs them."""
    from kazakami.simulation import Simulation

    return [name for name, _ in Simulation.STAGES]


# The sub-stages timed inside the stages (a sub-stage's time is also part of its parent's).
SUBSTAGES = {
    "bin": ["bin.cell_keys", "bin.counting_sort", "bin.permute"],
    "pair_pass": ["pair_pass.kernel"],
    "dt_limits": ["dt_limits.maxima_kernel"],
    "boundaries": [],  # filled per rule at run time: boundaries.<rule>, boundaries.finish
}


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

    def run(self, key, fn):
        """Call `fn()` and add its time to `key` (a `Simulation.clock`)."""
        return self.wrap(key, fn)()

    def patch(self, obj, name, key):
        fn = getattr(obj, name, None)
        if fn is None:
            self.missing.append(f"{key} ({getattr(obj, '__name__', obj)}.{name} not found)")
            return
        setattr(obj, name, self.wrap(key, fn))


def instrument(sim, timer: StageTimer, patch_globals: bool = True) -> list[str]:
    """Time the stages of `sim.step` (its `clock`) and the sub-stages inside them; returns the
    boundary sub-stage keys.

    Module- and class-level functions are wrapped once per process (`patch_globals`); the
    boundary rules of `sim` are wrapped on the instance."""
    import kazakami.boundaries.base as bbase
    import kazakami.neighbors as nb
    import kazakami.particles as kp
    import kazakami.physics.pair_pass as pp
    import kazakami.timestep as ts

    sim.clock = timer.run
    g = timer.patch if patch_globals else (lambda *a: None)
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


def stage_medians(steps: list[dict], keys: list[str]) -> tuple[dict, dict]:
    """Per stage: median wall seconds per step, and median CPU seconds per wall second."""
    stages, cpu_ratio = {}, {}
    for k in keys:
        vals = [s["stages"].get(k, 0.0) for s in steps]
        if any(vals):
            stages[k] = median(vals)
            cpu_ratio[k] = median([s["stages_cpu"].get(k, 0.0) / s["stages"][k] for s in steps
                                   if s["stages"].get(k)])
    rest = [s["wall_s"] - sum(s["stages"].get(k, 0.0) for k in step_stages()) for s in steps]
    stages[OTHER] = median(rest)
    if any(s["stages"].get("census") for s in steps):
        stages[OTHER + ".census"] = stages.pop("census", None)
        stages[OTHER + ".python"] = median([r - s["stages"].get("census", 0.0)
                                            for r, s in zip(rest, steps)])
    return stages, cpu_ratio


def stage_order(keys: list[str]) -> list[str]:
    """`keys` in the step's order, each stage followed by its sub-stages."""
    order = []
    for k in [*step_stages(), OTHER]:
        if k in keys:
            order.append(k)
        order += [s for s in keys if s.startswith(k + ".")]
    return order + [k for k in keys if k not in order]


def summarise_case(results: list[dict]) -> dict:
    """Medians over all measured steps of all repeats, plus the per-repeat medians."""
    steps = [s for r in results for s in r["steps"]]
    keys = [*step_stages(), "census"]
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
        "median_s_per_step": median([s["wall_s"] for s in steps]),
        "median_particle_steps_per_s": median([s["particle_steps_per_s"] for s in steps]),
        "best_particle_steps_per_s": max(s["particle_steps_per_s"] for s in steps),
        # steps during which the rest of the machine used less than IDLE_OTHER_CORES cores
        "idle_steps": len(idle),
        "idle_median_s_per_step": median([s["wall_s"] for s in idle]),
        "idle_median_particle_steps_per_s": median([s["particle_steps_per_s"] for s in idle]),
        "median_cpu_per_wall": median([s["cpu_s"] / s["wall_s"] for s in steps]),
        "median_other_cores": median([s["other_cores"] for s in steps]),
        "per_repeat_median_particle_steps_per_s": [
            median([s["particle_steps_per_s"] for s in r["steps"]]) for r in results],
        "particles_median": median([s["n"] for s in steps]),
        "flames_min": min(s["n_flame"] for s in steps),
        "flames_max": max(s["n_flame"] for s in steps),
        "pending_max": max(s["n_pending"] for s in steps),
        "dt_median": median([s["dt"] for s in steps]),
        "dt_limits": sorted({s["dt_limit"] for s in steps}),
        "stages_median_s": stages,
        "stages_median_cpu_per_wall": cpu_ratio,
        "idle_stages_median_s": idle_stages,
        "idle_stages_median_cpu_per_wall": idle_cpu,
        "build_s": median([r["build_s"] for r in results]),
        "preroll_steps": [r["preroll_steps"] for r in results],
        "peak_bytes_per_particle": median([m["peak_bytes_per_particle"] for m in mem]),
        "end_bytes_per_particle": median([m["end_bytes_per_particle"] for m in mem]),
        "peak_rss_mib": median([m["peak_rss"] / 2**20 for m in mem]),
        "baseline_rss_mib": median([m["baseline_rss"] / 2**20 for m in mem]),
        "particle_arrays_bytes_per_particle": median(
            [r["particle_arrays_bytes"] / r["n_max"] for r in results
             if r.get("particle_arrays_bytes")]),
        "pair_result_bytes_per_particle": median([r["pair_result_bytes"] / r["n_max"]
                                                  for r in results]),
        "not_instrumented": sorted({x for r in results for x in r["not_instrumented"]}),
        "code": sorted({f"{r['code']['git']}/{r['code']['src_sha1']}" for r in results
                        if r.get("code")}),
        "threads": {k: results[0][k] for k in ("numba_num_threads_config",
                                                "numba_threads_used", "threading_layer")},
    }
