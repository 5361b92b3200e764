"""The face impedance of the "farfield" upwind variant: its kernel against a slow reference,
its direction and size, its stability at a full-resolution step, and the hot gas it leaves
alone (the buoyant exit through the top, `hot_exit`). (A farfield run's restart is
`tests/test_simulation.py::test_resume_gives_identical_frames`: farfield is the default.)"""

import numpy as np
import pytest

from kazakami.boundaries import build_rules
from kazakami.boundaries.impedance import FaceImpedance
from kazakami.lattice import lattice_for
from kazakami.particles import Particles
from kazakami.physics.terms import face_impedance_decay, face_impedance_rate
from kazakami.scene import load_scene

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


@pytest.mark.parametrize(("free_rise", "T_exit", "v_exit"),
                         [(False, np.inf, 0.0), (True, np.inf, 0.0), (True, 288.0, 1.0),
                          (False, 800.0, 0.0)])
def test_kernel_against_a_slow_reference(free_rise, T_exit, v_exit):
    """Near each marked face the inward velocity relative to the far-field wind decays by
    `terms.face_impedance_decay`; pending and wall particles keep theirs, with `free_rise`
    so does gas hotter than T_a at the top face, and gas hotter than `T_exit` at any face while
    it moves out faster than `v_exit` relative to the wind."""
    p = _gas()
    dt = 0.01
    imp = FaceImpedance(FACES, BOX, 0.3, 10.0, WIND, free_rise, 288.0, T_exit, v_exit)
    want = p.velocity[: p.n].copy()
    for k in range(p.n):
        if p.kind[k] == 2 or p.pending[k]:
            continue
        for f in FACES:
            if free_rise and f == 3 and p.temperature[k] > 288.0:
                continue
            a = f // 2
            inward = 1.0 if f % 2 == 0 else -1.0
            if p.temperature[k] > T_exit and inward * (want[k, a] - WIND[a]) < -v_exit:
                continue
            d_b = p.position[k, a] if f % 2 == 0 else BOX[a] - p.position[k, a]
            want[k, a] = WIND[a] + face_impedance_decay(want[k, a] - WIND[a], d_b, 0.3, 10.0, dt)
    before = p.velocity[: p.n].copy()
    imp.damp(p, dt)
    assert np.allclose(p.velocity[: p.n], want, rtol=0, atol=1e-12)
    assert np.any(p.velocity[: p.n] != before, axis=1).sum() > 300  # many lie near a face


def test_outflow_is_pushed_back_inflow_held_back_the_wind_passes():
    dt = 1e-5  # small: the decay is the force -gamma u_n dt, to first order
    imp = FaceImpedance([0], BOX, 0.3, 10.0, (0.0, 0.0, 0.0), False, 288.0)
    p = Particles()
    p.add([[0.05, 2.0, 2.5], [0.05, 2.0, 2.5]], velocity=[[-2.0, 0.5, 0.0], [1.0, 0.0, 0.0]])
    imp.damp(p, dt)
    gamma = face_impedance_rate(0.05, 0.3, 10.0)
    assert gamma == pytest.approx(2 * 10.0 / 0.3 * (1 - 0.05 / 0.3))
    dv = p.velocity[:2] - [[-2.0, 0.5, 0.0], [1.0, 0.0, 0.0]]
    assert dv[0] == pytest.approx([gamma * 2.0 * dt, 0.0, 0.0], rel=1e-3)  # leaving: pushed in
    assert dv[1] == pytest.approx([-gamma * 1.0 * dt, 0.0, 0.0], rel=1e-3)  # drawn in: held back
    windy = FaceImpedance([0], BOX, 0.3, 10.0, (1.0, 0.0, 0.0), False, 288.0)
    p.velocity[1] = [1.0, 0.0, 0.0]
    windy.damp(p, 1.0)
    assert p.velocity[1, 0] == 1.0  # at the far-field wind's speed nothing resists


def test_a_long_step_relaxes_to_the_far_field_without_overshoot():
    """At `gamma dt = 4` (full-resolution steps give 4-11 at the default factor) the gas at the
    face ends between its velocity and the wind's; the explicit force would have sent it to -3
    times its inward speed."""
    imp = FaceImpedance([0], BOX, 0.3, 10.0, (0.5, 0.0, 0.0), False, 288.0)
    p = Particles()
    p.add([[0.0, 2.0, 2.5]], velocity=[[-1.5, 0.0, 0.0]])
    gamma = face_impedance_rate(0.0, 0.3, 10.0)
    imp.damp(p, 4.0 / gamma)
    assert -1.5 < p.velocity[0, 0] < 0.5
    assert p.velocity[0, 0] == pytest.approx(0.5 - 2.0 * np.exp(-4.0))


def test_hot_gas_leaving_fast_goes_freely_the_rest_is_answered():
    """With `T_exit` = T_a and `v_exit` = 1 (`hot_exit = "any"`, `v_min` 1) hot gas leaving
    through x+ at 3 keeps its velocity; hot gas leaving at 0.5, cold gas leaving at 3 and hot
    gas entering at 3 are still relaxed toward the far field."""
    imp = FaceImpedance([1], BOX, 0.3, 10.0, (0.0, 0.0, 0.0), False, 288.0, 288.0, 1.0)
    p = Particles()
    p.add([[BOX[0] - 0.05, 2.0, 2.5]] * 4,
          velocity=[[3.0, 0.0, 0.0], [0.5, 0.0, 0.0], [3.0, 0.0, 0.0], [-3.0, 0.0, 0.0]],
          temperature=[1200.0, 1200.0, 288.0, 1200.0])
    imp.damp(p, 0.01)
    decay = np.exp(-face_impedance_rate(0.05, 0.3, 10.0) * 0.01)
    assert p.velocity[0, 0] == 3.0  # hot, leaving fast: left alone
    assert p.velocity[1:4, 0] == pytest.approx([0.5 * decay, 3.0 * decay, -3.0 * decay])


def test_the_rule_leaves_hot_gas_per_hot_exit():
    """`[boundary.upwind] hot_exit` reaches the impedance: "any" (the farfield default) frees
    hot gas leaving faster than `v_min` at every face, "top" only at y+ under buoyancy; the
    resolved scene writes it only where there is an impedance."""
    for overrides, t_exit in (([], 288.0), (["boundary.upwind.hot_exit='top'"], np.inf)):
        scene = load_scene("fig9a", overrides=overrides, resolution=0.3)
        rule = next(r for r in build_rules(scene, lattice_for(scene)) if hasattr(r, "impedance"))
        assert rule.impedance.T_exit == t_exit and rule.impedance.v_exit == 1.0
    assert load_scene("fig9a").to_toml_dict()["boundary"]["upwind"]["hot_exit"] == "any"
    assert "hot_exit" not in load_scene("fig9a-upwind").to_toml_dict()["boundary"]["upwind"]
