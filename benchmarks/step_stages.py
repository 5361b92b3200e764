"""Where the time of `Simulation.step()` goes: wall and CPU time per stage, measured by
wrapping the functions the step calls (nothing in the package is edited; the wrappers cost
microseconds). Used by `step_throughput.py`."""

from __future__ import annotations

import time

from harness import median

OTHER = "other"  # the step minus its stages: the step record (census) and Python glue

# Top-level stages in the order `Simulation.step` runs them, and the sub-stages timed inside
# them (a sub-stage's time is also part of its parent's).
STAGES = ["emit", "radii", "bin", "pair_pass", "particle_terms", "dt_limits",
          "integrate", "complete_inflow", "boundaries"]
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


def stage_medians(steps: list[dict], keys: list[str]) -> tuple[dict, dict]:
    """Per stage: median wall seconds per step, and median CPU seconds per wall second."""
    stages, cpu_ratio = {}, {}
    for k in keys:
        vals = [s["stages"].get(k, 0.0) for s in steps]
        if any(vals):
            stages[k] = median(vals)
            cpu_ratio[k] = median([s["stages_cpu"].get(k, 0.0) / s["stages"][k] for s in steps
                                   if s["stages"].get(k)])
    rest = [s["wall_s"] - sum(s["stages"].get(k, 0.0) for k in STAGES) for s in steps]
    stages[OTHER] = median(rest)
    if any(s["stages"].get("census") for s in steps):
        stages[OTHER + ".census"] = stages.pop("census", None)
        stages[OTHER + ".python"] = median([r - s["stages"].get("census", 0.0)
                                            for r, s in zip(rest, steps)])
    return stages, cpu_ratio


def stage_order(keys: list[str]) -> list[str]:
    """`keys` in the step's order, each stage followed by its sub-stages."""
    order = []
    for k in [*STAGES, OTHER]:
        if k in keys:
            order.append(k)
        order += [s for s in keys if s.startswith(k + ".")]
    return order + [k for k in keys if k not in order]
