"""Boundary-rule benchmark: wall time of one fixed-inflow or upwind-inflow stage.

Builds a box with `--pending` inflow particles waiting outside the faces (as in a fixed-inflow
run: 18,000 pending of 120,000 particles were measured in `fig9a-inflow` at resolution 0.5) and
`--events` outflow events to answer, then times `FixedInflow.apply` (median of `--repeat`).

    python benchmarks/inflow_rules.py --events 3000 --pending 18000
"""

from __future__ import annotations

import argparse

import harness
import numpy as np

from kazakami.boundaries import StepContext
from kazakami.boundaries.fixed_inflow import FixedInflow
from kazakami.faces import FACE_INDEX, place_at_distance
from kazakami.lattice import lattice_for
from kazakami.particles import AIR, Particles
from kazakami.physics.pair_pass import PairResult
from kazakami.scene import load_scene

SIDES = [FACE_INDEX[f] for f in ("x-", "x+", "z-", "z+")]


def one_stage(scene, events: int, pending: int, seed: int) -> harness.Sample:
    lat = lattice_for(scene)
    box = np.array(lat.size)
    rng = np.random.default_rng(seed)
    p = Particles(capacity=pending + events + 16)
    faces = rng.choice(SIDES, size=pending)
    pos = rng.random((pending, 3)) * box
    for f in SIDES:
        block = pos[faces == f]
        place_at_distance(block, f, box, -lat.r_air * rng.random())
        pos[faces == f] = block
    p.add(pos, radius=lat.r_air, kind=AIR, pending=True)
    pair = PairResult(max(p.n, 1))
    ctx = StepContext(p, pair, box, rng, 10**9, lat.r_air, scene.air.mass,
                      scene.air.temperature, 0.0, 0.01)
    ctx.events.outflow[FACE_INDEX["y+"]] = events
    rule = FixedInflow(SIDES, scene, lat)
    with harness.stopwatch() as s:
        rule.apply(ctx)
    return s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--events", type=int, default=3000)
    ap.add_argument("--pending", type=int, default=18000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--resolution", type=float, default=0.5)
    args = ap.parse_args()
    machine = harness.print_header("boundary rules: one fixed-inflow stage")
    scene = load_scene("fig9a-inflow", resolution=args.resolution)
    one_stage(scene, 10, 10, 0)  # compile
    timer = harness.Timer([one_stage(scene, args.events, args.pending, s)
                           for s in range(args.repeat)])
    print(f"fixed inflow: {args.events} events, {args.pending} pending: "
          f"{timer.line(unit='ms')}")
    harness.print_footer(machine)


if __name__ == "__main__":
    main()
