"""The fused per-particle loops against the stages they replace, bit for bit: the particle
terms and the step limits' maxima in the pair pass's last loop (`pair_pass(...,
particle_terms)`), the ignition heating in the integrator's (`integrate(..., heat_rate,
heat_target)`)."""

import numpy as np
from test_pair_pass import R_AIR, _cloud

from kazakami.neighbors import bin_particles
from kazakami.particles import FLAME
from kazakami.physics.pair_pass import pair_pass
from kazakami.physics.particle_pass import add_ignition_heating, add_particle_terms
from kazakami.physics.terms import MPS
from kazakami.timestep import _maxima, integrate

TERMS = (3.0, 9.8, 288.0, 40.0, 2000.0)  # c_buo, gravity, T_a, c_rad, T_max
DT, T_A, C_INT = 1e-3, 288.0, 15.0


def _state(seed):
    p, box = _cloud(seed, n=1200)
    flames = np.flatnonzero(p.kind == FLAME)
    p.heat_rate[flames[::2]] = 5e4  # half the flames ignite, some of them past their target
    p.heat_target[flames[::2]] = np.where(np.arange(len(flames[::2])) % 3 == 0, 200.0, 1500.0)
    bin_particles(p, box, 1.1 * R_AIR)
    return p, box


def _copy(p):
    return {k: v.copy() for k, v in p.arrays().items()}


def _run(p, box, fused):
    grid = bin_particles(p, box, 1.1 * R_AIR)  # already in cell order: the same rows
    faces = np.array([1, 1, 0, 1, 1, 0], bool)
    out = pair_pass(p, grid, box, faces, 0.8, C_INT, 0.1, 0.5, MPS,
                    particle_terms=TERMS if fused else None)
    n = p.n
    acc, tdot = out.acc[:n], out.tdot[:n]
    if fused:
        maxima = out.maxima
    else:
        add_particle_terms(p.temperature, p.kind, p.pending, n, acc, tdot, *TERMS)
        maxima = _maxima(p.velocity, acc, p.mass, out.stiffness[:n], p.kind, p.pending, n)
    state = {"acc": acc.copy(), "maxima": np.array(maxima)}
    if not fused:
        add_ignition_heating(p.temperature, p.heat_rate, p.heat_target, tdot, n, DT)
    heat = (p.heat_rate, p.heat_target) if fused else ()
    support = integrate(p.position, p.velocity, p.temperature, acc, tdot, p.kind, p.pending, n,
                        DT, T_A, p.mass, p.radius, box, ~faces, C_INT, *heat)
    state.update(tdot=tdot.copy(), support=np.array(support), **_copy(p))
    return state


def test_fused_loops_give_the_bits_of_the_separate_stages():
    for seed in (0, 1):
        p, box = _state(seed)
        q = _state(seed)[0]
        assert (p.heat_rate > 0).sum() > 10
        one, two = _run(p, box, fused=False), _run(q, box, fused=True)
        assert one.keys() == two.keys()
        for k in one:
            assert np.array_equal(one[k], two[k]), k
        assert (one["heat_rate"] == 0).sum() > (p.kind != FLAME).sum()  # some stopped heating


def test_radius_maxima_are_numpys():
    from kazakami.neighbors import radius_maxima

    r = np.random.default_rng(3).choice([R_AIR, 1.05 * R_AIR, 1.3 * R_AIR, 1.84 * R_AIR], 5000)
    cut = 1.1 * R_AIR
    assert radius_maxima(r, len(r), cut) == (r[r <= cut].max(), r[r > cut].max())
    assert radius_maxima(r, 0, cut) == (-np.inf, -np.inf)
    small = np.full(100, R_AIR)
    assert radius_maxima(small, 100, cut) == (R_AIR, -np.inf)
