"""The inflow particle lifecycle (§4.4), through the whole step."""

import numpy as np
import pytest

from kazakami.boundaries.faces import FACE_INDEX
from kazakami.particles import AIR
from kazakami.scene import validate_scene
from kazakami.simulation import Simulation


def test_pending_coasts_pushes_and_completes_when_inside():
    scene = validate_scene({"domain": {"size": [3.0, 3.0, 3.0]}, "air": {"settle": "none"},
                            "boundary": {"setting": "upwind", "upwind": {"v_min": 1e9}}})
    sim = Simulation(scene)
    p = sim.particles
    r = sim.r_air
    face = FACE_INDEX["x-"]
    p.add([[-r, 1.5 + 0.05, 1.5 + 0.03]], velocity=[0.7, 0.0, 0.0], mass=0.025, radius=r,
          kind=AIR, pending=True, inflow_face=face)
    (tracked,) = np.flatnonzero(p.pending)
    the_id = p.id[tracked]
    pushed = False
    completed_at = None
    while sim.time < 1.0:
        before = p.position[p.id == the_id][0].copy()
        sim.step()
        q = np.flatnonzero(p.id == the_id)[0]
        x = p.position[q, 0]
        if completed_at is None:
            assert np.array_equal(p.velocity[q], [0.7, 0.0, 0.0])  # feels nothing
            assert p.position[q, 1:] == pytest.approx(before[1:], abs=0)
            if p.pending[q]:
                assert x <= p.radius[q]
            else:
                assert x > p.radius[q]
                completed_at = sim.time
        # it pushes its neighbours (which would otherwise stay at rest on the lattice)
        near = np.linalg.norm(p.position - p.position[q], axis=1) < 0.4
        near[q] = False
        pushed |= bool(np.abs(p.velocity[near]).max() > 1e-3)
    assert pushed
    assert completed_at is not None and abs(completed_at - 2 * r / 0.7) < 0.05
