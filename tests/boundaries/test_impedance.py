"""The face impedance of the "farfield" upwind variant: its kernel against a slow reference,
its direction and size, and the buoyant exit through the top. (A farfield run's restart is
`tests/test_simulation.py::test_resume_gives_identical_frames`: farfield is the default.)"""

import numpy as np
import pytest

from kazakami.boundaries.impedance import FaceImpedance
from kazakami.particles import Particles
from kazakami.physics.terms import face_impedance

BOX = np.array([6.0, 4.0, 5.0])
FACES = [0, 1, 3, 5]  # x-, x+, y+, z+
WIND = (0.4, 0.0, -0.2)


def _gas(n=5000, seed=3):
    rng = np.random.default_rng(seed)
    p = Particles()
    p.add(rng.uniform(-0.05, 1.05, (n, 3)) * BOX, velocity=rng.normal(size=(n, 3)),
          temperature=rng.uniform(250.0, 1500.0, n),
          kind=rng.integers(0, 3, n).astype(np.uint8), pending=rng.random(n) < 0.1)
    return p


@pytest.mark.parametrize("free_rise", [False, True])
def test_kernel_against_a_slow_reference(free_rise):
    """Each marked face pushes along its inward normal by `terms.face_impedance` of the inward
    velocity relative to the far-field wind; pending and wall particles get nothing, and with
    `free_rise` neither does gas hotter than T_a at the top face."""
    p = _gas()
    imp = FaceImpedance(FACES, BOX, 0.3, 10.0, WIND, free_rise, 288.0)
    acc = np.random.default_rng(2).normal(size=(p.n, 3))
    want = acc.copy()
    for k in range(p.n):
        if p.kind[k] == 2 or p.pending[k]:
            continue
        for f in FACES:
            if free_rise and f == 3 and p.temperature[k] > 288.0:
                continue
            a, sign = f // 2, (1.0 if f % 2 == 0 else -1.0)
            d_b = p.position[k, a] if f % 2 == 0 else BOX[a] - p.position[k, a]
            u_n = sign * (p.velocity[k, a] - WIND[a])
            want[k, a] += sign * face_impedance(u_n, d_b, 0.3, 10.0)
    before = acc.copy()
    imp.add_to(p, acc)
    assert np.allclose(acc, want, rtol=0, atol=1e-12)
    assert np.any(acc != before, axis=1).sum() > 300  # many rows lie within a layer of a face


def test_outflow_is_pushed_back_inflow_held_back_the_wind_passes():
    imp = FaceImpedance([0], BOX, 0.3, 10.0, (0.0, 0.0, 0.0), False, 288.0)
    p = Particles()
    p.add([[0.05, 2.0, 2.5], [0.05, 2.0, 2.5]], velocity=[[-2.0, 0.5, 0.0], [1.0, 0.0, 0.0]])
    acc = np.zeros((2, 3))
    imp.add_to(p, acc)
    push = 2 * 10.0 / 0.3 * (1 - 0.05 / 0.3)
    assert acc[0] == pytest.approx([push * 2.0, 0.0, 0.0])  # leaving through x-: pushed in
    assert acc[1] == pytest.approx([-push * 1.0, 0.0, 0.0])  # drawn in: held back
    windy = FaceImpedance([0], BOX, 0.3, 10.0, (1.0, 0.0, 0.0), False, 288.0)
    acc[:] = 0.0
    windy.add_to(p, acc)
    assert acc[1, 0] == 0.0  # at the far-field wind's speed nothing resists

