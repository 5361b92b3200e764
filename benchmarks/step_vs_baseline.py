"""The step of this checkout against a baseline commit's, interleaved in one process on a real
state: the ratio of a change, measured where the machine's drift hits both sides alike.

Both packages are imported side by side: the baseline's `src/kazakami` (extracted by
`harness.baseline`) copied under the name `kazakami_<sha>` (the package imports itself
relatively only), the checkout's as `kazakami`. Each builds its own `Simulation` from the newest
checkpoint of a run folder (`kazakami run SCENE -o RUN`), and the sides then step in turn,
the order alternating, `--steps` each (after `--warmup`). Since they start from the same state,
the sides do the same work; after every round the script compares their particles bit for bit
(and says how far they drifted where they are not identical). The functions `Simulation.step`
calls are wrapped by timers (each package's own, found by name), for the stages.

    python benchmarks/step_vs_baseline.py /tmp/perf_state/fig9a_1s --baseline a71bc76
    python benchmarks/step_vs_baseline.py RUN --baseline a71bc76 --threads 1,2 --steps 4

RUN's `scene.toml` is read by both sides, so a baseline older than one of its keys needs RUN
made by the baseline's code (`PYTHONPATH=/tmp/kazakami-baseline-<sha>/src python -m
kazakami.cli run ...`), and `--set-checkout KEY=TOML` then gives the checkout's side a key
the baseline lacks: for `a71bc76`, `--set-checkout 'boundary.upwind.hot_exit="top"'` (its
behaviour).
"""

from __future__ import annotations

import argparse
import importlib
import shutil
import sys
import time
from pathlib import Path

import harness
from harness.baseline import baseline_src, resolve
from harness.stages import StageTimer

# Module-level functions that `Simulation.step` calls (by the name it imports them under), and
# the kernels inside them: whichever a package has are timed.
STAGE_FUNCTIONS = {
    "simulation": ["bin_particles", "pair_pass", "step_limits", "integrate", "complete_inflow",
                   "add_ignition_heating", "after_pairs"],
    "neighbors": ["_cell_keys", "counting_sort"],
    "physics.pair_pass": ["_zero", "_small_pairs", "_large_pairs", "_finish"],
    "timestep": ["_maxima"],
}
METHODS = ["_emit", "_update_radii", "_particle_terms", "_apply_boundaries"]
COMPARED = ["position", "velocity", "temperature", "radius", "id"]


def import_as(src: Path, name: str):
    """`src/kazakami` imported as package `name`: a copy beside it, under the same root (not a
    link: numba's cache, kept beside the sources, names the package it was compiled in)."""
    alias_root = src.parent / "alias"
    copy = alias_root / name
    if not copy.exists():
        shutil.copytree(src / "kazakami", copy,
                        ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    sys.path.insert(0, str(alias_root))
    return importlib.import_module(name)


def instrument(pkg, timer: StageTimer) -> None:
    """Wrap the package's stage functions (once per package: its sides share `timer`)."""
    for module, names in STAGE_FUNCTIONS.items():
        mod = importlib.import_module(f"{pkg.__name__}.{module}")
        for n in names:
            if hasattr(mod, n):
                timer.patch(mod, n, f"{module.rpartition('.')[2]}.{n}")
    particles = importlib.import_module(f"{pkg.__name__}.particles").Particles
    for n in ("permute", "census"):
        timer.patch(particles, n, f"particles.{n}")


def build(pkg, run: Path, overrides=()):
    loader = importlib.import_module(f"{pkg.__name__}.scene.loader")
    ckpt = importlib.import_module(f"{pkg.__name__}.io.checkpoint")
    simulation = importlib.import_module(f"{pkg.__name__}.simulation")
    scene = loader.load_scene(run / "scene.toml", overrides)
    path = ckpt.list_checkpoints(run)[-1]
    return simulation.Simulation.from_checkpoint(scene, path), path


def differences(a, b) -> dict:
    """Per field: 0.0 where `a` and `b` hold the same bits, else the largest difference."""
    import numpy as np

    out = {}
    if a.n != b.n:
        return {"n": float(abs(a.n - b.n))}
    for f in COMPARED:
        x, y = getattr(a, f), getattr(b, f)
        out[f] = 0.0 if np.array_equal(x, y) else float(np.max(np.abs(x - y)))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="a run folder with a checkpoint")
    ap.add_argument("--baseline", default="a71bc76", metavar="COMMIT")
    ap.add_argument("--new", metavar="COMMIT",
                    help="compare this commit's code (extracted too) instead of the checkout's")
    ap.add_argument("--steps", type=int, default=6, help="measured steps per side")
    ap.add_argument("--warmup", type=int, default=1)
    ap.add_argument("--threads", default="2", help="numba thread counts, e.g. 1,2")
    ap.add_argument("--set-checkout", action="append", default=[], metavar="KEY=TOML",
                    help="a scene key for the checkout's (or --new's) side only: one the "
                         "baseline lacks, to give both sides the same physics")
    ap.add_argument("--json", metavar="PATH")
    args = ap.parse_args(argv)

    import numba

    import kazakami

    sha = resolve(args.baseline)
    base = import_as(baseline_src(sha), f"kazakami_{sha[:8]}")
    new_name = "checkout"
    if args.new:
        new_sha = resolve(args.new)
        kazakami = import_as(baseline_src(new_sha), f"kazakami_{new_sha[:8]}")
        new_name = f"new {new_sha[:8]}"
    threads = [int(t) for t in args.threads.split(",")]
    machine = harness.print_header(f"step vs baseline {sha[:8]}: {args.run}, threads {threads}")
    sides = {}
    for name, pkg in ((f"baseline {sha[:8]}", base), (new_name, kazakami)):
        timer = StageTimer()
        instrument(pkg, timer)
        for t in threads:
            sim, path = build(pkg, args.run, args.set_checkout if pkg is kazakami else ())
            for n in METHODS:
                timer.patch(sim, n, f"sim.{n}")
            sides[(name, t)] = {"sim": sim, "timer": timer, "steps": []}
    print(f"state: {path} ({sides[next(iter(sides))]['sim'].particles.n:,} particles)")
    keys = list(sides)
    worst = {}
    for k in range(args.warmup + args.steps):
        order = keys if k % 2 == 0 else keys[::-1]
        for key in order:
            s = sides[key]
            numba.set_num_threads(key[1])
            s["timer"].reset()
            c0, t0 = time.process_time(), time.perf_counter()
            s["sim"].step()
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            if k >= args.warmup:
                s["steps"].append({"wall_s": wall, "cpu_s": cpu,
                                   "stages": dict(s["timer"].current),
                                   "stages_cpu": dict(s["timer"].cpu)})
        for t in threads:
            d = differences(sides[(f"baseline {sha[:8]}", t)]["sim"].particles,
                            sides[(new_name, t)]["sim"].particles)
            for f, v in d.items():
                worst[f] = max(worst.get(f, 0.0), v)
        if k >= args.warmup:
            print(f"round {k + 1}: " + ", ".join(
                f"{n} {t}T {sides[(n, t)]['steps'][-1]['wall_s'] * 1e3:.0f} ms"
                for n, t in keys), flush=True)

    med = harness.median
    stage_keys = sorted({st for s in sides.values() for x in s["steps"] for st in x["stages"]})
    for what, total, stages in (("wall", "wall_s", "stages"), ("CPU", "cpu_s", "stages_cpu")):
        print(f"\nmedian {what} ms per step" + "".join(f"{n[:17] + ' ' + str(t) + 'T':>22}"
                                                     for n, t in keys))
        for st in [*stage_keys, "step"]:
            vals = [med([x[total] if st == "step" else x[stages].get(st, 0.0)
                         for x in sides[key]["steps"]]) for key in keys]
            if any(vals):
                print(f"{st:32}" + "".join(f"{v * 1e3:22.1f}" for v in vals))
    n = sides[keys[0]]["sim"].particles.n
    print()
    for t in threads:
        for what in ("wall_s", "cpu_s"):
            b = med([x[what] for x in sides[(f"baseline {sha[:8]}", t)]["steps"]])
            c = med([x[what] for x in sides[(new_name, t)]["steps"]])
            print(f"{t} thread(s), {what[:-2]}: baseline {b:.3f} s, {new_name} {c:.3f} s per step: "
                  f"ratio {b / c:.3f} ({n / c / 1e6:.2f} M particle-steps/s)")
    if len(threads) > 1:
        for name in (f"baseline {sha[:8]}", new_name):
            one = med([x["wall_s"] for x in sides[(name, threads[0])]["steps"]])
            two = med([x["wall_s"] for x in sides[(name, threads[-1])]["steps"]])
            print(f"{name}: {threads[-1]} threads against {threads[0]}: {one / two:.3f}x")
    print("bit for bit against the baseline: " + ("identical" if not any(worst.values()) else
          "differs: " + ", ".join(f"{f} {v:.3g}" for f, v in worst.items() if v)))
    harness.print_footer(machine)
    harness.write_json(args.json, {
        "baseline": sha, "state": str(path), "particles": n, "threads": threads,
        "worst_difference": worst, "machine": machine,
        "sides": {f"{k[0]} {k[1]}T": v["steps"] for k, v in sides.items()}})
    return 0


if __name__ == "__main__":
    sys.exit(main())
