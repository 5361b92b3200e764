"""A steady wind through a box with upwind inflow (issue: crossflow), against plain outflow.

Box 8 x 5 x 8 with a wall floor, every other face open, settled atmosphere, air started at
`u = (2, 0, 0)`, no explosion, 3 s. See docs/upwind.md for the measured figures (the default
keeps 76% of the wind at 3 s; before its exclusion and density changes it kept 56-67%)."""

import numpy as np
import pytest

from kazakami.boundaries.faces import FACE_INDEX
from kazakami.scene import validate_scene
from kazakami.simulation import Simulation

OPEN = ("x-", "x+", "y+", "z-", "z+")


def _wind(face_rule, duration):
    scene = validate_scene({
        "domain": {"size": [8.0, 5.0, 8.0]},
        "air": {"velocity": [2.0, 0.0, 0.0]},
        "boundary": {"y-": "wall", **dict.fromkeys(OPEN, face_rule)},
        "scene": {"duration": duration},
    })
    sim = Simulation(scene)
    n0 = sim.n_air_init
    inflow = np.zeros(6, np.int64)
    counts = []
    while sim.time < duration - 1e-9:
        rec = sim.step()
        inflow += rec.events.inflow
        counts.append(rec.counts["n_air"] + rec.counts["n_pending"])
    p = sim.particles
    core = (p.kind != 2) & np.all((p.position > 1.0) & (p.position < sim.box - 1.0), axis=1)
    return n0, np.array(counts), float(p.velocity[core, 0].mean()), inflow


@pytest.mark.slow
def test_upwind_keeps_a_steady_wind_and_plain_outflow_loses_it():
    n0, counts, ux, inflow = _wind({"type": "outflow", "inflow": "upwind"}, 3.0)
    assert np.abs(counts / n0 - 1.0).max() < 0.05  # the count holds within 5%
    assert ux >= 0.7 * 2.0  # measured 1.51 (docs/upwind.md)
    assert inflow[FACE_INDEX["x-"]] > inflow[[FACE_INDEX[f] for f in OPEN if f != "x-"]].max()

    n0, counts, ux_outflow, _ = _wind("outflow", 1.0)
    assert ux_outflow < 0.25 * 2.0  # without inflow the wind is gone within a second
    assert counts[-1] < 0.9 * n0
