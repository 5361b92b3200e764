"""Physical terms against analytic solutions and conservation laws (§3)."""

import numpy as np
import pytest

from kazakami.particles import AIR, FLAME, WALL
from kazakami.physics.particle_pass import update_radii
from kazakami.physics.terms import radiation_exact, radius_from_temperature
from kazakami.scene import validate_scene
from kazakami.simulation import Simulation


def _closed_empty_box(**model):
    walls = dict.fromkeys(("x-", "x+", "y-", "y+", "z-", "z+"), "wall")
    return validate_scene({"domain": {"size": [6.0, 6.0, 6.0]}, "boundary": walls,
                           "air": {"settle": "none"}, "model": model,
                           "scene": {"duration": 2.0}})


def _lone_particle(T0=1800.0, **model):
    sim = Simulation(_closed_empty_box(**model))
    p = sim.particles
    p.remove(np.ones(p.n, bool))  # nothing but one hot particle in the middle of nowhere
    p.add([[3.0, 3.0, 3.0]], temperature=T0, mass=0.025, kind=FLAME)
    sim.T_max = 1800.0
    return sim


def test_lone_particle_follows_radiation_ode():
    sim = _lone_particle(c_buo=0.0)
    T_a, c_rad = 288.0, 1000.0
    worst = 0.0
    while sim.time < 2.0 - 1e-12:
        sim.step()
        exact = radiation_exact(1800.0, sim.time, c_rad, T_a, 1800.0)
        worst = max(worst, abs(sim.particles.temperature[0] - exact) / exact)
    assert sim.particles.temperature[0] < 1200.0  # it really cooled
    assert worst < 0.005


def test_lone_particle_buoyant_acceleration():
    c_buo, g, T_a = 0.5, 9.8, 288.0
    sim = _lone_particle(T0=900.0, c_buo=c_buo, c_rad=0.0)
    rec = sim.step()
    expected = c_buo * g * (900.0 - T_a) / T_a
    assert sim.particles.velocity[0, 1] == pytest.approx(expected * rec.dt, rel=1e-12)
    assert np.allclose(sim.particles.velocity[0, [0, 2]], 0.0)


def _pair(**model):
    sim = Simulation(_closed_empty_box(c_buo=0.0, c_rad=0.0, **model))
    p = sim.particles
    p.remove(np.ones(p.n, bool))
    p.add([[2.9, 3.0, 3.0], [3.15, 3.05, 2.98]], velocity=[[0.3, -0.1, 0.2], [-0.2, 0.4, 0.0]],
          temperature=[1500.0, 400.0], mass=0.025, kind=FLAME)
    return sim


def test_conduction_conserves_summed_temperature():
    sim = _pair()
    total = sim.particles.temperature.sum()
    sim.step()
    T = sim.particles.temperature
    assert T[0] < 1500.0 or T[1] < 1500.0
    assert abs(T.max() - T.min()) < 1100.0  # they exchanged heat
    assert T.sum() == pytest.approx(total, rel=1e-12)


def test_repulsion_and_viscosity_conserve_momentum():
    sim = _pair()
    p = sim.particles
    before = (p.mass[:, None] * p.velocity).sum(axis=0)
    speeds = np.linalg.norm(p.velocity, axis=1).copy()
    for _ in range(3):
        sim.step()
    after = (p.mass[:, None] * p.velocity).sum(axis=0)
    assert not np.allclose(np.linalg.norm(p.velocity, axis=1), speeds)  # they interacted
    assert np.allclose(after, before, atol=1e-14)


def test_face_impedance_is_the_acoustic_pressure_spread_over_one_layer():
    """`terms.face_impedance_rate`: zero beyond one spacing, and the push `-gamma u_n`
    integrates over the layer to `-c u_n`, the acoustic pressure `rho c u_n` per unit of density
    (the plane-wave impedance)."""
    from kazakami.physics.terms import face_impedance_rate

    s, c, u_n = 0.28, 11.5, -0.7  # gas leaving at 0.7
    d = np.linspace(0.0, s, 200_001)
    gamma = np.array([face_impedance_rate(x, s, c) for x in d])
    assert face_impedance_rate(s, s, c) == 0.0 and face_impedance_rate(2 * s, s, c) == 0.0
    assert np.trapezoid(-gamma * u_n, d) == pytest.approx(-c * u_n, rel=1e-6)
    assert (gamma >= 0).all() and gamma[0] == pytest.approx(2 * c / s)
    assert face_impedance_rate(-0.1, s, c) == gamma[0]  # outside the face: the full rate


def test_face_impedance_decay_solves_its_ode_for_any_step():
    """`face_impedance_decay` is the exact solution of `du/dt = -gamma u`: n steps give
    `u0 exp(-gamma t)`, at a step where an explicit force would flip the sign (`gamma dt = 1.7`)
    or grow (`gamma dt = 4`), and for small steps it is that force's update."""
    from kazakami.physics.terms import face_impedance_decay, face_impedance_rate

    s, c, d_b, u0 = 0.28, 11.5, 0.07, -2.0
    gamma = face_impedance_rate(d_b, s, c)
    for gamma_dt in (1.7, 4.0):
        dt, u = gamma_dt / gamma, u0
        for _ in range(5):
            u = face_impedance_decay(u, d_b, s, c, dt)
            assert u0 < u < 0.0  # relaxes toward the far field, never past it
        assert u == pytest.approx(u0 * np.exp(-gamma * 5 * dt), rel=1e-12)
    dt = 1e-6
    step = face_impedance_decay(u0, d_b, s, c, dt) - u0
    assert step == pytest.approx(-gamma * u0 * dt, rel=gamma * dt)  # to first order


def test_update_radii_is_eq_7_8_for_every_fluid_particle():
    """Ambient air takes a radius computed once; it must be the formula's, as for the rest."""
    k, m_air, T_a = 0.003, 0.025, 288.0
    temperature = np.array([T_a, T_a, 289.0, 1800.0, T_a])
    mass = np.array([m_air, 2 * m_air, m_air, m_air, m_air])  # the second: heavier, at T_a
    kind = np.array([AIR, AIR, AIR, FLAME, WALL], np.uint8)
    radius = np.full(5, -1.0)
    update_radii(temperature, mass, radius, kind, 5, k, T_a, m_air)
    expected = radius_from_temperature(mass, temperature, k)
    np.testing.assert_allclose(radius[:4], expected[:4], rtol=1e-15)
    assert radius[4] == -1.0  # walls keep theirs


def test_radiation_with_the_current_maximum_cools_the_hottest_at_c_rad():
    """`[model] t_max = "current"`: the hottest particle is its own T_max, so eq. 12 gives it
    dT/dt = -c_rad exactly: a lone flame cools linearly, T0 - c_rad t, down to T_a + 1."""
    sim = _lone_particle(c_buo=0.0, t_max="current")
    T_a, c_rad = 288.0, 1000.0
    while sim.time < 1.8 - 1e-12:
        sim.step()
        T = sim.particles.temperature[0]
        if 1800.0 - c_rad * sim.time > T_a + 1.0:
            assert pytest.approx(1800.0 - c_rad * sim.time, abs=1e-6) == T
    assert T_a <= sim.particles.temperature[0] < T_a + 1.0  # then slow, and never below T_a
