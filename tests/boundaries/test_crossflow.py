"""A steady wind through a box with upwind inflow (issue: crossflow), against plain outflow.

Box 8 x 5 x 8 with a wall floor, every other face open, settled atmosphere, air started at
`u = (2, 0, 0)`, no explosion, 3 s. See docs/upwind.md for the measured figures (the default,
a settled crystal under the smoothed rule, keeps 75-84% of the wind at 3 s over three seeds; with
the paper's cap the crystal's wind turns round)."""

import numpy as np
import pytest

from kazakami.boundaries.faces import FACE_INDEX
from kazakami.scene import validate_scene
from kazakami.simulation import Simulation

OPEN = ("x-", "x+", "y+", "z-", "z+")


def _wind(face_rule, duration, upwind=None):
    scene = validate_scene({
        "domain": {"size": [8.0, 5.0, 8.0]},
        "air": {"velocity": [2.0, 0.0, 0.0]},
        "boundary": {"y-": "wall", **dict.fromkeys(OPEN, face_rule), "upwind": upwind or {}},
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
    # the count holds, and by the rule's own density test and exclusion, below its cap of 1.1
    # (measured at most 1.054 N_air_init)
    assert counts.max() < 1.08 * n0 and counts.min() > 0.95 * n0
    assert ux >= 0.7 * 2.0  # measured 1.50 (docs/upwind.md)
    assert inflow[FACE_INDEX["x-"]] > inflow[[FACE_INDEX[f] for f in OPEN if f != "x-"]].max()

    # the crystal atmosphere holds ~5% less air than a wind needs: with the paper's cap the
    # upwind rule may only refill to its count, and the wind turns round (measured -0.61 at 1 s)
    boundary = {"type": "outflow", "inflow": "upwind"}
    _, _, ux_paper_cap, _ = _wind(boundary, 1.0, upwind={"cap": 1.0})
    assert ux_paper_cap < 0.25 * 2.0

    n0, counts, ux_outflow, _ = _wind("outflow", 1.0)
    assert ux_outflow < 0.25 * 2.0  # without inflow the wind is gone within a second
    assert counts[-1] < 0.9 * n0
