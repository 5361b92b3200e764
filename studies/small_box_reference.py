"""The far-boundary reference of `tests/boundaries/test_lateral_explosion.py`: its 12 x 5 x 6
box's explosion (600 flames at 10 toward x+ over 1 s, no buoyancy) in a 36 x 10 x 18 box with
outflow faces, the source 12 in from x- and 6 from z-, 3 s. Prints what the test measures, over
the small box's region: the air in it over its start (the least after the first third of the
steps: the test's `fill`), the mean x-velocity of that air at the end (drift), the flames in it
and their front p90 in the small box's coordinates.

    python studies/small_box_reference.py [--seed S]

Backs the test's thresholds and docs/history/upwind.md, "The impedance's factor at full
resolution".
"""

from __future__ import annotations

import argparse

import numpy as np

from kazakami.scene import validate_scene
from kazakami.simulation import Simulation

OFFSET_X, OFFSET_Z = 12.0, 6.0  # where the small box's origin sits in the far box
SMALL = (12.0, 5.0, 6.0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    scene = validate_scene({
        "domain": {"size": [36.0, 10.0, 18.0]}, "model": {"c_buo": 0.0},
        "boundary": {"y-": "wall", **dict.fromkeys(("x-", "x+", "y+", "z-", "z+"), "outflow")},
        "explosion": [{"position": [3.0 + OFFSET_X, 1.5, 3.0 + OFFSET_Z], "radius": 0.8,
                       "count": 600, "duration": 1.0, "velocity": [10.0, 0.0, 0.0]}],
        "scene": {"duration": 3.0, "seed": args.seed},
    })
    sim = Simulation(scene)

    def inside(p):
        x = p.position - np.array([OFFSET_X, 0.0, OFFSET_Z])
        return ((x >= 0.0) & (x < np.array(SMALL))).all(axis=1)

    p = sim.particles
    air0 = int((inside(p) & (p.kind == 0) & ~p.pending).sum())
    fill = []
    while sim.time < scene.scene.duration - 1e-9:
        sim.step()
        p = sim.particles
        fill.append(int((inside(p) & (p.kind == 0) & ~p.pending).sum()) / air0)
    air = inside(p) & (p.kind == 0) & ~p.pending
    flames = inside(p) & (p.kind == 1)
    front = np.percentile(p.position[flames, 0] - OFFSET_X, 90)
    print(f"seed {args.seed}: air in the region {air0} at the start, fill "
          f"{min(fill[len(fill) // 3:]):.3f} (end {fill[-1]:.3f}), drift "
          f"{p.velocity[air, 0].mean():+.3f}, flames in it {int(flames.sum())}, front p90 "
          f"{front:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
