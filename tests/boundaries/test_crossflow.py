"""A steady wind through a box with upwind inflow, against plain outflow (issue 13's wind test).

Box 8 x 5 x 8 with a wall floor, every other face open, settled atmosphere, air started at the
wind, no explosion. The default rule ("farfield": the face impedance measures the flow against
the far-field wind, so a wind at that speed passes freely) must keep at least 70% of the wind's
speed in the core, within 10 degrees, with the count within 5% (docs/upwind.md has the 6 s
figures); with the paper's cap the "smoothed" rule lets the crystal's wind turn round, and
without inflow the wind is gone within a second."""

import numpy as np
import pytest

from kazakami.boundaries.faces import FACE_INDEX
from kazakami.scene import validate_scene
from kazakami.simulation import Simulation

OPEN = ("x-", "x+", "y+", "z-", "z+")
UPWIND = {"type": "outflow", "inflow": "upwind"}


def _wind(face_rule, duration, upwind=None, wind=(2.0, 0.0, 0.0)):
    scene = validate_scene({
        "domain": {"size": [8.0, 5.0, 8.0]},
        "air": {"velocity": list(wind)},
        "boundary": {"y-": "wall", **dict.fromkeys(OPEN, face_rule), "upwind": upwind or {}},
        "scene": {"duration": duration},
    })
    sim = Simulation(scene)
    n0 = sim.n_air_init
    inflow = np.zeros(6, np.int64)
    counts, times = [], []
    while sim.time < duration - 1e-9:
        rec = sim.step()
        inflow += rec.events.inflow
        counts.append(rec.counts["n_air"] + rec.counts["n_pending"])
        times.append(sim.time)
    p = sim.particles
    core = (p.kind != 2) & np.all((p.position > 1.0) & (p.position < sim.box - 1.0), axis=1)
    return n0, np.array(times), np.array(counts), p.velocity[core].mean(axis=0), inflow


def _turn(u, wind):
    """Degrees between the core's horizontal mean velocity and the wind."""
    a, b = np.array([u[0], u[2]]), np.array([wind[0], wind[2]])
    return np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))


@pytest.mark.slow
@pytest.mark.parametrize("wind", [(2.0, 0.0, 0.0), (1.5, 0.0, 1.5)])
def test_the_default_rule_keeps_a_steady_wind(wind):
    n0, _, counts, u, inflow = _wind(UPWIND, 3.0, wind=wind)
    speed = float(np.hypot(wind[0], wind[2]))
    assert np.hypot(u[0], u[2]) >= 0.7 * speed  # measured 2.02 of 2 and 2.10 of 2.12
    assert _turn(u, wind) < 10.0  # measured 0.6 and 0.6 degrees
    # from the first step: the farfield cap (1.05) holds the diagonal wind's first second, which
    # fills the crystal to 1.076 under a cap of 1.1 (measured 0.959-1.043 along x, 0.986-1.050
    # diagonally)
    assert (np.abs(counts / n0 - 1.0) < 0.05).all()
    assert inflow[FACE_INDEX["x-"]] > inflow[FACE_INDEX["x+"]]


@pytest.mark.slow
def test_the_paper_rule_loses_the_wind():
    """The ratchet of SPEC §8: fastest-first clones of the candidates' own velocities turn the
    wind (measured: 153 degrees off along x, 47 degrees and 41% of its speed diagonally)."""
    _, _, _, u, _ = _wind(UPWIND, 3.0, upwind={"variant": "paper"}, wind=(1.5, 0.0, 1.5))
    assert _turn(u, (1.5, 0.0, 1.5)) > 10.0 or np.hypot(u[0], u[2]) < 0.7 * np.hypot(1.5, 1.5)


@pytest.mark.slow
def test_without_the_rule_or_under_the_paper_cap_the_wind_is_lost():
    # the crystal atmosphere holds ~5% less air than a wind needs: with the paper's cap the
    # smoothed rule may only refill to its count, and the wind turns round (measured -0.61 at 1 s)
    _, _, _, u, _ = _wind(UPWIND, 1.0, upwind={"variant": "smoothed", "cap": 1.0})
    assert u[0] < 0.25 * 2.0

    n0, _, counts, u, _ = _wind("outflow", 1.0)
    assert u[0] < 0.25 * 2.0  # without inflow the wind is gone within a second
    assert counts[-1] < 0.9 * n0
