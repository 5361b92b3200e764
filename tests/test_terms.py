"""Physical terms against analytic solutions and conservation laws (§3)."""

import numpy as np
import pytest

from kazakami.particles import FLAME
from kazakami.physics.terms import radiation_exact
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
    """`terms.face_impedance`: zero beyond one spacing, and its integral over the layer is
    `-c u_n`, the acoustic pressure `rho c u_n` per unit of density (the plane-wave impedance)."""
    from kazakami.physics.terms import face_impedance

    s, c, u_n = 0.28, 11.5, -0.7  # gas leaving at 0.7
    d = np.linspace(0.0, s, 200_001)
    a = np.array([face_impedance(u_n, x, s, c) for x in d])
    assert face_impedance(u_n, s, s, c) == 0.0 and face_impedance(u_n, 2 * s, s, c) == 0.0
    assert np.trapezoid(a, d) == pytest.approx(-c * u_n, rel=1e-6)
    assert (a >= 0).all() and a[0] == pytest.approx(2 * c / s * 0.7)  # pushed back inward
    assert face_impedance(u_n, -0.1, s, c) == a[0]  # outside the face: the full push

