"""The pair kernels alone (`_small_pairs`, `_large_pairs`) of this checkout against a baseline
commit's, interleaved in one process on one binned state: the ratio of a kernel change without
the rest of the step.

The state is the newest checkpoint of a run folder (`kazakami run SCENE -o RUN`), its radii
updated and binned once by the checkout's code. Both sides then run the same kernel on the
same arrays, into their own output arrays (zeroed outside the timer), the order alternating,
`--repeat` times after one warm-up; the CPU time of both parities is recorded. After the
warm-up the outputs (and the walls' force) are compared bit for bit. Faster to iterate on
than `step_vs_baseline.py` (no `Simulation` per side, no other stage), but it says nothing
about the step: quote that script for the step.

    python benchmarks/pair_kernels_vs_baseline.py /tmp/perf2_state/fig9a_1s --baseline 8a71654
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
from pathlib import Path

import harness
from harness.baseline import baseline_src, resolve
from step_vs_baseline import import_as

KERNELS = ("small", "large")


def binned_state(run: Path):
    """The arrays and grid of `run`'s newest checkpoint, radii updated and binned."""
    from kazakami.io.checkpoint import list_checkpoints
    from kazakami.scene.loader import load_scene
    from kazakami.simulation import Simulation

    sim = Simulation.from_checkpoint(load_scene(run / "scene.toml"), list_checkpoints(run)[-1])
    sim._update_radii()
    sim._bin()
    return sim


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="a run folder with a checkpoint")
    ap.add_argument("--baseline", default="8a71654", metavar="COMMIT")
    ap.add_argument("--repeat", type=int, default=6, help="measured calls per side and kernel")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--json", metavar="PATH")
    args = ap.parse_args(argv)

    import numba
    import numpy as np

    import kazakami  # noqa: F401  (first: it picks numba's threading layer, OpenMP)

    numba.set_num_threads(args.threads)
    sha = resolve(args.baseline)
    base = import_as(baseline_src(sha), f"kazakami_{sha[:8]}")
    mods = {f"baseline {sha[:8]}": importlib.import_module(f"{base.__name__}.physics.pair_pass"),
            "checkout": importlib.import_module("kazakami.physics.pair_pass")}
    machine = harness.print_header(f"pair kernels vs baseline {sha[:8]}: {args.run}, "
                                   f"{args.threads} thread(s)")
    sim = binned_state(args.run)
    p, g, m = sim.particles, sim.grid, sim.scene.model
    n = p.n
    print(f"{n:,} particles, {g.n_small:,} small rows, fine grid {g.dims.tolist()}, "
          f"coarse {g.cdims.tolist()}")
    arrays = (p.position, p.velocity, p.temperature, p.radius, p.kind, p.pending, g.origin, g.h,
              g.dims, g.start)
    outs = {k: (np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n), np.zeros(n), np.zeros(n),
                np.zeros(n)) for k in mods}

    def call(key, kernel):
        pp, out = mods[key], outs[key]
        for x in out:
            x[:] = 0.0
        wall = np.zeros(3)
        c0 = time.process_time()
        for parity in (0, 1):
            if kernel == "small":
                wall += pp._small_pairs(parity, *arrays, g.r_small_max, m.c_int, m.c_con,
                                        sim.wkind, *out)
            else:
                wall += pp._large_pairs(parity, *arrays, g.H, g.cdims, g.cstart, g.r_small_max,
                                        g.r_large_max, m.c_int, m.c_con, sim.wkind, *out)
        return time.process_time() - c0, wall

    keys = list(mods)
    report = {"baseline": sha, "particles": n, "threads": args.threads, "kernels": {}}
    for kernel in KERNELS if g.has_large else KERNELS[:1]:
        times = {k: [] for k in keys}
        walls = {}
        for r in range(args.repeat + 1):
            for key in keys if r % 2 == 0 else keys[::-1]:
                t, walls[key] = call(key, kernel)
                if r:
                    times[key].append(t)
            if r == 0:
                a, b = outs[keys[0]], outs[keys[1]]
                same = (all(np.array_equal(x, y) for x, y in zip(a, b))
                        and np.array_equal(walls[keys[0]], walls[keys[1]]))
                worst = max(float(np.abs(x - y).max() / max(np.abs(x).max(), 1e-300))
                            for x, y in zip(a, b))
        tb, tn = (harness.median(times[k]) for k in keys)
        print(f"{kernel} rows' pairs, CPU ms (median of {args.repeat}): {keys[0]} {tb * 1e3:.1f}, "
              f"checkout {tn * 1e3:.1f}: ratio {tb / tn:.3f}; "
              + ("the same bits" if same else f"differ: largest relative {worst:.3g}"))
        report["kernels"][kernel] = {"times_s": times, "identical": same, "worst": worst}
    harness.print_footer(machine)
    harness.write_json(args.json, report)
    return 0


if __name__ == "__main__":
    sys.exit(main())
