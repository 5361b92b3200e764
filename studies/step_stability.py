"""How large may the time step be? Energy drift against each step limit's constant.

A closed box (six wall faces) holds a settled atmosphere and a small explosion that ignites
`--flames` flames; viscosity, conduction, radiation and buoyancy are switched off, so that the
model is conservative (`kazakami.analysis.energy`). Once the flames are made and have
heated (t = `--settle-time`), the state is copied and advanced for `--duration` seconds under
each value of one limit's constant (`--limit c_stiff|cfl|c_acc`), the other limits switched
off (`--keep-others`: at their defaults); the table gives, per value, the steps, the mean
step, and the largest drift `max |E(t) - E(0)|` over the run in units of the kinetic energy
at its start. Semi-implicit Euler is symplectic: below its stability limit the energy error
stays bounded and shrinks with the step (not always in proportion), above it the error grows
without bound (a blow-up).

    python studies/step_stability.py --limit c_stiff --values 0.5 1 1.4 1.7 2 2.4 2.8

Backs docs/model.md, "Step limits, and the measurements that chose them".
"""

from __future__ import annotations

import argparse
import math
import time

from study_plan import harness

from kazakami import Simulation, load_scene
from kazakami.analysis.energy import kinetic_energy, mechanical_energy


def closed_box(args) -> object:
    side = args.size
    return load_scene("demo", overrides=[
        f"domain.size=[{side},{side},{side}]", "scene.duration=100", "scene.fps=0.01",
        *[f'boundary."{f}"="wall"' for f in ("x-", "x+", "y-", "y+", "z-", "z+")],
        "model.c_vis=0", "model.c_con=0", "model.c_rad=0", "model.c_buo=0",
        f"explosion[0].position=[{side / 2},{side / 2},{side / 2}]",
        f"explosion[0].count={args.flames}", "explosion[0].duration=0.1",
        f"explosion[0].velocity=[{args.speed},0,0]", "explosion[0].radius=0.5",
    ], resolution=args.resolution)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--limit", choices=["c_stiff", "cfl", "c_acc"], default="c_stiff")
    ap.add_argument("--values", nargs="+", type=float, default=[0.5, 1.0, 1.4, 1.7, 2.0, 2.4])
    ap.add_argument("--size", type=float, default=5.0, help="side of the closed box")
    ap.add_argument("--flames", type=int, default=400)
    ap.add_argument("--speed", type=float, default=5.0, help="the flames' initial speed")
    ap.add_argument("--resolution", type=float, default=1.0)
    ap.add_argument("--settle-time", type=float, default=0.3)
    ap.add_argument("--duration", type=float, default=1.0)
    ap.add_argument("--samples", type=int, default=40, help="energy samples per run")
    ap.add_argument("--keep-others", action="store_true",
                    help="keep the other limits at their defaults instead of switching them off")
    args = ap.parse_args(argv)

    machine = harness.print_header(f"step stability: {args.limit} = "
                                   f"{', '.join(f'{v:g}' for v in args.values)}")
    scene = closed_box(args)
    sim = Simulation(scene)
    while sim.time < args.settle_time:
        sim.step()
    arrays, meta = sim.checkpoint_state()
    print(f"closed box {sim.box.round(2).tolist()}, {sim.particles.n:,} particles "
          f"({sim.counts()['n_flame']} flames), from t = {sim.time:.2f} s for {args.duration} s; "
          f"{args.limit} varied, the other limits "
          f"{'at their defaults' if args.keep_others else 'off'}\n")
    print(f"| {args.limit} | steps | mean dt (ms) | largest drift / E_kin(0) | v_max at end | "
          "M particle-steps/s |")
    print("|---|---|---|---|---|---|")
    off = {} if args.keep_others else {"dt_max": 1.0, "cfl": 1e9, "c_acc": 1e9, "c_stiff": 1e9}
    for value in args.values:
        limits = off | {args.limit: value}
        s = scene.model_copy(update={"time": scene.time.model_copy(update=limits)})
        run = Simulation(s, _state={"arrays": {k: v.copy() for k, v in arrays.items()},
                                    "meta": meta})
        e_kin0 = kinetic_energy(run.particles)
        e0 = mechanical_energy(run)
        t_end = run.time + args.duration
        every = args.duration / args.samples
        next_sample, drift, steps, t0 = run.time + every, 0.0, 0, time.perf_counter()
        blown = False
        timer = harness.Timer()
        while run.time < t_end:
            with timer.measure(particles=run.particles.n):
                rec = run.step()
            steps += 1
            if not math.isfinite(rec.v_max) or rec.v_max > 1e3:
                blown = True
                break
            if run.time >= next_sample:
                drift = max(drift, abs(mechanical_energy(run) - e0))
                next_sample += every
        mean_dt = 1e3 * (run.time - (t_end - args.duration)) / max(steps, 1)
        verdict = "blew up" if blown else f"{drift / e_kin0:.3g}"
        rate = timer.stats()["particle_steps_per_s"]["median"]
        print(f"| {value:g} | {steps} | {mean_dt:.2f} | {verdict} | {rec.v_max:.2f} | "
              f"{rate / 1e6:.2f} |  ({time.perf_counter() - t0:.0f} s)", flush=True)
    harness.print_footer(machine)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
