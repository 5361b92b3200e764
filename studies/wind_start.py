"""How a steady wind starts and holds under upwind inflow, per settle start packing and cap.

The box of `tests/boundaries/test_crossflow.py` (8 x 5 x 8, wall floor, upwind inflow on every
other face, air started at `--wind`, default u = (2, 0, 0)): prints, for each `[air] packing`,
the median inward speed of the air within 3 r of the upstream face x- over the first steps, the
time of the first outflow and of the first injection on x-, the core wind every simulated
second (speed of the core's mean horizontal velocity @ its turn from the imposed direction;
core = the air at least 1 unit from every face), and at the end the air count against
`N_air_init` and the injections per face. Used to find why the FCC start lost the wind under
the paper's cap and what cap it needs (`kazakami/settle/packing.py`, docs/upwind.md).

    python studies/wind_start.py                      # both packings, 0.2 s
    python studies/wind_start.py --packing fcc --duration 6 --seed 2
    python studies/wind_start.py --packing fcc --duration 4 --cap 1.0 --wind 1.5,1.5 \
        --variant smoothed

Backs docs/history/upwind.md, "A steady wind" and "The default atmosphere (the crystal) and the
cap".
"""

from __future__ import annotations

import argparse

import numpy as np
from study_plan import harness

OPEN = ("x-", "x+", "y+", "z-", "z+")


def measure(packing: str, duration: float, cap: float | None, wind: tuple[float, float],
            seed: int, variant: str = "farfield", impedance: float | None = None,
            model: dict | None = None) -> None:
    from kazakami.scene import validate_scene
    from kazakami.simulation import Simulation

    scene = validate_scene({
        "domain": {"size": [8.0, 5.0, 8.0]},
        "air": {"velocity": [wind[0], 0.0, wind[1]], "packing": packing},
        "boundary": {"y-": "wall", **{f: {"type": "outflow", "inflow": "upwind"} for f in OPEN},
                     "upwind": {"cap": cap, "variant": variant, "impedance": impedance}},
        "scene": {"duration": duration, "seed": seed},
        "model": model or {},
    })
    sim = Simulation(scene)
    first_out = first_in = None
    inflow = np.zeros(6, np.int64)
    step, next_report, most = 0, 1.0, 0
    heading = np.arctan2(wind[1], wind[0])
    steps = harness.Timer()
    while sim.time < duration - 1e-9:
        with steps.measure(particles=sim.particles.n):
            rec = sim.step()
        step += 1
        inflow += rec.events.inflow
        p = sim.particles
        most = max(most, p.count(0))
        if first_out is None and rec.events.outflow.sum() > 0:
            first_out = sim.time
        if first_in is None and rec.events.inflow[0] > 0:
            first_in = sim.time
        if step in (1, 3, 6, 12, 20):
            air = (p.kind[: p.n] == 0) & ~p.pending[: p.n]
            near = air & (p.position[: p.n, 0] < 3.0 * sim.r_air)
            print(f"{packing:>10}  t {sim.time:.3f}  x- inward speed, median "
                  f"{np.median(p.velocity[: p.n][near, 0]):.2f}")
        if sim.time >= next_report - 1e-9:
            core = (p.kind != 2) & np.all((p.position > 1.0) & (p.position < sim.box - 1.0),
                                          axis=1)
            u = p.velocity[core].mean(axis=0)
            turn = np.degrees((np.arctan2(u[2], u[0]) - heading + np.pi) % (2 * np.pi) - np.pi)
            print(f"{packing:>10}  t {sim.time:.2f}  core wind {np.hypot(u[0], u[2]):.2f} "
                  f"@ {turn:+.0f} deg")
            next_report += 1.0
    out = "none" if first_out is None else f"{first_out:.3f}"
    inn = "none" if first_in is None else f"{first_in:.3f}"
    print(f"{packing:>10}  first outflow at t {out}, first x- injection at t {inn}; at t "
          f"{sim.time:.2f}: air + pending {sim.particles.count(0) / sim.n_air_init:.3f} "
          f"N_air_init (at most {most / sim.n_air_init:.3f}; N_air_init {sim.n_air_init}, cap "
          f"{scene.boundary.upwind.cap_factor}), injections per face (x-, x+, y-, y+, z-, z+) "
          f"{inflow.tolist()}")
    print(f"{packing:>10}  steps: {steps.line(noun='steps')}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--packing", choices=("disordered", "fcc"), action="append",
                    help="the settle's start (repeatable; default both)")
    ap.add_argument("--duration", type=float, default=0.2, help="simulated seconds (0.2)")
    ap.add_argument("--cap", type=float, default=None,
                    help="[boundary.upwind] cap in units of N_air_init (default: the variant's)")
    ap.add_argument("--wind", default="2,0", help="initial wind u_x,u_z (2,0)")
    ap.add_argument("--seed", type=int, default=1, help="scene seed (1)")
    ap.add_argument("--variant", choices=("farfield", "smoothed", "paper"), default="farfield",
                    help="[boundary.upwind] variant (farfield, the default)")
    ap.add_argument("--impedance", type=float, default=None,
                    help="[boundary.upwind] impedance (default: the variant's)")
    ap.add_argument("--model", action="append", default=[], metavar="KEY=VALUE",
                    help="a [model] constant, e.g. c_vis=0.0025 (repeatable; issue 25's readings)")
    args = ap.parse_args(argv)
    model = {k: float(v) for k, _, v in (m.partition("=") for m in args.model)}
    wind = tuple(float(v) for v in args.wind.split(","))
    if len(wind) != 2:
        ap.error(f"--wind: expected two numbers u_x,u_z, got {args.wind!r}")
    machine = harness.print_header(f"wind start: u = {args.wind}, {args.duration:g} s")
    for packing in args.packing or ["disordered", "fcc"]:
        measure(packing, args.duration, args.cap, wind, args.seed, args.variant, args.impedance,
                model)
    harness.print_footer(machine)


if __name__ == "__main__":
    main()
