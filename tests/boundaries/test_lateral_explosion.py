"""Issue 13's failure modes on a small box: a lateral explosion (600 flames at 10 toward x+,
no buoyancy) in a 12 x 5 x 6 box with upwind inflow on every open face, 3 s.

In a domain whose faces are far away (docs/reproduction.md: the far-boundary reference) the
cloud stops once the push is over, the air around it comes to rest and almost no flame leaves.
The default rule keeps that: its face impedance answers the push as the outside air would.
"smoothed" turns the box into a wind tunnel that blows the flames out, and the paper's rule
drifts the whole atmosphere and carries the cloud with it (measured at 3 s, with frames between
steps, commit `28ec4ae`: air drift 0.08, 0.32 and 3.18; flames left 600, 529 and 582 of
600; flame front p90 4.4, 5.1 and 8.7; air count from 1 s at least 0.91, 0.86 and 0.96 of the
initial. With steps landing on frames the paper's rule had blown out 107 flames, and `farfield`
had kept 0.94 of the air: the upwind rules inject per step, so they depend on the step)."""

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
    assert runs["farfield"]["fill"] > 0.9  # after the first second
    assert runs["smoothed"]["fill"] < 0.9
    assert runs["farfield"]["front"] > SOURCE_X + RADIUS


@pytest.mark.slow
def test_the_flames_stay_as_in_a_larger_domain(runs):
    assert runs["farfield"]["flames"] >= 0.97 * COUNT
    assert runs["smoothed"]["flames"] < 0.9 * COUNT
    assert runs["paper"]["front"] > runs["farfield"]["front"] + 3.0  # carried off by the drift
