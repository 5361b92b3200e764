"""Issue 13's failure modes on a small box: a lateral explosion (600 flames at 10 toward x+,
no buoyancy) in a 12 x 5 x 6 box with upwind inflow on every open face, 3 s.

In a domain whose faces are far away the cloud stops once the push is over, the air around it
comes to rest, almost no flame leaves, and the hot cloud's expansion pushes some air out of the
box's region: `python studies/small_box_reference.py --seed S` (the same source in a 36 x 10 x
18 box with outflow faces) gives, for seeds 1 and 2, the region's air at least 0.885 and 0.886
of its start after the first second, drift +0.020 and +0.018, all 600 flames in it, front p90
4.51 and 4.55. The default rule keeps that: its face impedance answers the push as the outside
air would. "smoothed" turns the box into a wind tunnel that blows the flames out, and the
paper's rule drifts the whole atmosphere and carries the cloud with it (measured at 3 s at
`e7724f0` with the factor 1 set: fill 0.885, 0.856 and 0.963; drift +0.06, +0.32 and +3.07;
flames left 600, 526 and 570; front p90 4.33, 5.08 and 8.83). At the factor 10 of before
the box stays fuller than the far box's region (fill 0.909, drift +0.09, front 4.44): the
face holds its air in."""

import numpy as np
import pytest

from kazakami.scene import validate_scene
from kazakami.simulation import Simulation

OPEN = ("x-", "x+", "y+", "z-", "z+")
SOURCE_X, RADIUS, COUNT = 3.0, 0.8, 600


def _run(variant, duration=3.0):
    scene = validate_scene({
        "domain": {"size": [12.0, 5.0, 6.0]}, "model": {"c_buo": 0.0},
        "boundary": {"y-": "wall", **{f: {"type": "outflow", "inflow": "upwind"} for f in OPEN},
                     "upwind": {"variant": variant}},
        "explosion": [{"position": [SOURCE_X, 1.5, 3.0], "radius": RADIUS, "count": COUNT,
                       "duration": 1.0, "velocity": [10.0, 0.0, 0.0]}],
        "scene": {"duration": duration},
    })
    sim = Simulation(scene)
    fill = []
    while sim.time < duration - 1e-9:
        rec = sim.step()
        fill.append((rec.counts["n_air"] + rec.counts["n_pending"]) / sim.n_air_init)
    p = sim.particles
    air, flames = (p.kind == 0) & ~p.pending, p.kind == 1
    return {"fill": min(fill[len(fill) // 3:]), "drift": float(p.velocity[air, 0].mean()),
            "flames": int(flames.sum()), "front": float(np.percentile(p.position[flames, 0], 90))}


@pytest.fixture(scope="module")
def runs():
    return {v: _run(v) for v in ("farfield", "smoothed", "paper")}


@pytest.mark.slow
def test_no_drift(runs):
    assert abs(runs["farfield"]["drift"]) < 0.25
    assert runs["smoothed"]["drift"] > 0.3 and runs["paper"]["drift"] > 1.0


@pytest.mark.slow
def test_no_stall_the_box_stays_full_and_the_cloud_is_not_pushed_back(runs):
    # after the first second; the far box's region: 0.885 (seeds 1, 2: 0.885, 0.886)
    assert abs(runs["farfield"]["fill"] - 0.885) < 0.015
    assert runs["smoothed"]["fill"] < 0.87
    assert runs["farfield"]["front"] > SOURCE_X + RADIUS


@pytest.mark.slow
def test_the_flames_stay_as_in_a_larger_domain(runs):
    assert runs["farfield"]["flames"] >= 0.97 * COUNT
    assert runs["smoothed"]["flames"] < 0.9 * COUNT
    assert runs["paper"]["front"] > runs["farfield"]["front"] + 3.0  # carried off by the drift
