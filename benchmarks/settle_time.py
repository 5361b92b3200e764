"""Settle benchmark: the Fig. 9(a) atmosphere settled cold, then loaded from the cache.

Prints the settle's wall time, force evaluations, neighbour-list rebuilds, removed particles,
final largest acceleration (from the pair pass), the time to load the result from the cache,
and how many cores other processes used meanwhile (from /proc/stat; a shared machine slows the
settle down by that much). The numba kernels are compiled first on a tiny box (reported as
"JIT warm-up"), so the settle time is the settle's own.

    python benchmarks/settle_time.py                  # fig9a, a temporary cache folder
    python benchmarks/settle_time.py --scene demo --json out.json
    python benchmarks/settle_time.py --packing disordered  # start from the §4 lattice (21 min)
    python benchmarks/settle_time.py --wait-idle 300  # wait for a quiet machine first

`OMP_WAIT_POLICY=PASSIVE` is set unless the environment already sets it: with numba's OpenMP
threading layer, idle worker threads otherwise spin between parallel regions and, on two cores,
take the CPU from the Python code that runs between the kernels (measured: 3-4x slower FIRE).
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import argparse
import sys
import tempfile
import time

import harness


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="fig9a", help="scene file or built-in name (fig9a)")
    ap.add_argument("--packing", choices=("disordered", "fcc"), default=None,
                    help="the settle's start (air.packing; default: the scene's)")
    ap.add_argument("--cache-dir", default=None, help="cache folder (default: a temporary one)")
    ap.add_argument("--wait-idle", type=float, default=0.0, metavar="S",
                    help="wait up to S seconds for a quiet machine before measuring")
    ap.add_argument("--progress", action="store_true", help="show the settle's progress bar")
    ap.add_argument("--json", default=None, help="also write the numbers to this file")
    args = ap.parse_args(argv)

    machine = harness.print_header(f"settle time: {args.scene}")
    import numba
    import numpy as np

    from kazakami.lattice import lattice_for
    from kazakami.scene import load_scene, validate_scene
    from kazakami.settle import settle_atmosphere

    scene = load_scene(args.scene, overrides=[f'air.packing="{args.packing}"'] if args.packing
                       else ())
    lattice = lattice_for(scene)
    n_air, n_wall = lattice.counts()
    print(f"scene {args.scene} (packing {scene.air.packing}): size "
          f"{tuple(round(v, 3) for v in lattice.size)}, cells {lattice.cells}, walls "
          f"{', '.join(lattice.walls) or 'none'}; lattice {n_air:,} air + {n_wall:,} wall")

    t = time.perf_counter()
    s = lattice.spacing
    tiny = validate_scene(
        {"domain": {"size": [6 * s, 4 * s, 6 * s]}, "boundary": {"setting": "upwind"}}
    )
    settle_atmosphere(tiny, cache_dir=False)
    jit = time.perf_counter() - t
    print(f"JIT warm-up (tiny settle, numba cache as found): {jit:.1f} s; "
          f"{numba.get_num_threads()} threads, layer {numba.threading_layer()}, "
          f"OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY')}")

    if args.wait_idle > 0:
        harness.wait_for_idle(args.wait_idle, window=5.0)

    with tempfile.TemporaryDirectory(prefix="kazakami-settle-") as tmp:
        cache_dir = args.cache_dir or tmp
        with harness.stopwatch() as s_cold:
            cold = settle_atmosphere(scene, lattice, cache_dir=cache_dir, progress=args.progress)
        cold_s, load = s_cold.wall_s, s_cold.other_cores
        if cold.cached:
            print("note: the result was already in the cache folder given; pass an empty one "
                  "for a cold settle")
        t = time.perf_counter()
        warm = settle_atmosphere(scene, lattice, cache_dir=cache_dir)
        warm_s = time.perf_counter() - t
        same = bool(np.array_equal(warm.air_position, cold.air_position))

    out = {
        "scene": args.scene,
        "packing": scene.air.packing,
        "lattice_air": n_air,
        "wall": n_wall,
        "settled_air": int(len(cold.air_position)),
        "settle_seconds": round(cold_s, 2),
        "force_evaluations": cold.iterations,
        "removed": cold.removed,
        "removed_percent": round(100.0 * cold.removed / n_air, 3),
        "max_acceleration": cold.max_acceleration,
        "tolerance": scene.air.settle_tolerance,
        "cache_load_seconds": round(warm_s, 3),
        "cache_hit": bool(warm.cached),
        "cache_identical": same,
        "others_cores_during_settle": None if load is None else round(load, 2),
        "threads": numba.get_num_threads(),
        "jit_warmup_seconds": round(jit, 2),
    }
    print(f"cold settle:  {cold_s:8.1f} s  ({cold.iterations:,} force evaluations, "
          f"{1e3 * cold_s / max(cold.iterations, 1):.1f} ms each)")
    print(f"removed:      {cold.removed:,} of {n_air:,} air ({out['removed_percent']:.2f}%), "
          f"{len(cold.air_position):,} left")
    print(f"max |a|:      {cold.max_acceleration:.4g} (tolerance {scene.air.settle_tolerance})")
    print(f"cache load:   {warm_s:8.3f} s  (hit: {warm.cached}, identical: {same})")
    if load is not None:
        print(f"other processes used {load:.2f} cores on average during the settle")
    harness.print_footer(machine)
    harness.write_json(args.json, {**out, "machine": machine})
    return 0


if __name__ == "__main__":
    sys.exit(main())
