"""How far is the stiffness limit from the integrator's true stability edge?

`kazakami.analysis.spectrum` assembles the repulsion's exact Hessian and finds `omega_max`;
semi-implicit Euler is stable while `omega_max dt < 2`. This prints, for the scene's atmosphere
at rest and at the times `--at` of its run, `omega_max`, the step at the edge, the stiffness
limit's step at the scene's `c_stiff`, `omega_max dt` there, the `c_stiff` that would reach the
edge, and `omega_max^2` over the limit's scalar bound `max 2K/m`.

    python studies/stiffness_spectrum.py fig9a --resolution 0.4 --at 0 1 3

Backs docs/model.md, "Step limits, and the measurements that chose them".
"""

from __future__ import annotations

import argparse

from study_plan import harness

from kazakami import Simulation, load_scene
from kazakami.analysis.spectrum import stability_edge


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("--resolution", type=float, default=1.0)
    ap.add_argument("--at", nargs="+", type=float, default=[0.0], help="times of the run (s)")
    ap.add_argument("--set", action="append", default=[], help="scene overrides, KEY=VALUE")
    args = ap.parse_args(argv)
    machine = harness.print_header(f"stiffness spectrum: {args.scene} at {args.resolution:g}")
    scene = load_scene(args.scene, overrides=args.set, resolution=args.resolution)
    sim = Simulation(scene, progress=True)
    c_stiff = scene.time.c_stiff
    print("| t (s) | active fluid | omega_max (1/s) | edge dt (ms) | limit at c_stiff "
          f"{c_stiff:g} (ms) | omega_max dt there | c_stiff at the edge | omega^2 / max 2K/m |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for t in sorted(args.at):
        while sim.time < t - 1e-9:
            sim.step()
        e = stability_edge(sim)
        dt = c_stiff * e.dt_per_c_stiff
        print(f"| {sim.time:.2f} | {e.particles:,} | {e.omega_max:.1f} | {1e3 * e.dt_edge:.2f} | "
              f"{1e3 * dt:.2f} | {e.omega_max * dt:.2f} | {e.c_stiff_edge:.2f} | "
              f"{e.over_bound:.3f} |", flush=True)
    harness.print_footer(machine)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
