"""The SciPy + numpy reference step of tests/reference_step.py against kazakami's kernels.

The reference re-writes the formulas in numpy and sums with `np.bincount` in pair order, while
the pair pass sums per particle in cell order; the same pairs and the same terms are found, so
the outputs differ only by the rounding of the sums. That is bounded by (number of terms) x eps
x (sum of the terms' absolute values), ~1e-14 of it here, so 1e-9 of that scale is a generous
bound that still catches any missing, extra or wrong term (which are O(1) of it)."""

import numpy as np
import pytest

pytest.importorskip("scipy")

import reference_step as ref

from kazakami.neighbors import bin_particles
from kazakami.particles import AIR, FLAME, WALL, Particles
from kazakami.physics.pair_pass import pair_pass
from kazakami.physics.particle_pass import add_particle_terms, update_radii
from kazakami.physics.terms import LINEAR, MPS
from kazakami.scene.schema import Time
from kazakami.timestep import integrate, step_limits

K, MASS, T_A = 0.003, 0.025, 288.0
R_AIR = (3 * K * MASS * T_A / (4 * np.pi)) ** (1 / 3)
RTOL = 1e-9


def _params(weight="linear", **kw):
    return ref.ReferenceParams(c_dis=0.8, c_int=15.0, c_vis=0.1, c_con=0.5, weight=weight,
                               c_buo=0.5, gravity=9.8, T_a=T_A, c_rad=1000.0, T_max=1800.0,
                               k=K, r_air=R_AIR, **kw)


def _cloud(seed, n=2000):
    """Mixed air (288 K and warm), flames at 1800 K (radius from temperature), walls; some
    particles near or beyond the faces, some pending inflow ones."""
    rng = np.random.default_rng(seed)
    box = np.array([4.0, 3.0, 4.0])
    kind = rng.choice([AIR, FLAME, WALL], n, p=[0.65, 0.25, 0.10]).astype(np.uint8)
    temp = np.where(kind == FLAME, 1800.0, np.where(rng.random(n) < 0.3,
                                                    rng.uniform(T_A, 600.0, n), T_A))
    temp[kind == WALL] = T_A
    radius = np.where(kind == WALL, R_AIR, (3 * K * MASS * temp / (4 * np.pi)) ** (1 / 3))
    pos = rng.uniform(-0.05, 1.05, (n, 3)) * box
    p = Particles(capacity=n)
    p.add(pos, velocity=rng.normal(size=(n, 3)), temperature=temp, mass=MASS, radius=radius,
          kind=kind, pending=(rng.random(n) < 0.05) & (kind == AIR))
    return p, box


def _kazakami_forces(p, box, open_face, prm, wkind):
    """kazakami's pair pass + particle pass (the arrays of `p` are re-sorted in place)."""
    grid = bin_particles(p, box, 1.1 * R_AIR)
    out = pair_pass(p, grid, box, open_face, prm.c_dis, prm.c_int, prm.c_vis, prm.c_con, wkind)
    add_particle_terms(p.temperature, p.kind, p.pending, p.n, out.acc, out.tdot, prm.c_buo,
                       prm.gravity, prm.T_a, prm.c_rad, prm.T_max)
    return out


def _reference_forces(p, box, open_face, prm, **kw):
    return ref.reference_forces(p.position, p.velocity, p.temperature, p.radius, p.mass, p.kind,
                                box, open_face, prm, pending=p.pending, scales=True, **kw)


@pytest.mark.parametrize("weight", ["linear", "mps"])
def test_reference_forces_equal_kazakami(weight):
    p, box = _cloud(0)
    open_face = np.array([1, 0, 0, 1, 1, 1], bool)  # x-, y+, z-, z+ open
    prm = _params(weight)
    out = _kazakami_forces(p, box, open_face, prm, MPS if weight == "mps" else LINEAR)
    want = _reference_forces(p, box, open_face, prm)
    n = p.n
    err = ref.agreement(want, out.acc[:n], out.tdot[:n], out.density[:n])
    for name in ("acc", "tdot", "density"):
        assert err[f"{name}_rel_scale"] <= RTOL, (name, err)
        assert err[f"{name}_rel_global"] <= RTOL, (name, err)
    scale = np.abs(want["stiffness"]).max()
    assert np.abs(out.stiffness[:n] - want["stiffness"]).max() <= RTOL * scale
    assert np.abs(out.u_avg[:n] - want["u_avg"]).max() <= RTOL * np.abs(want["u_avg"]).max()
    # the cloud exercises every term: neighbours, flames, walls, open faces, pending rows
    active = (p.kind != WALL) & ~p.pending
    assert (want["density"][active] > 0).mean() > 0.8
    assert want["n_pairs"] > 3 * n
    assert np.all(want["acc"][~active] == 0) and np.any(p.pending)
    virtual = np.zeros(n, bool)
    for face in np.flatnonzero(open_face):
        axis, lower = face // 2, face % 2 == 0
        d_b = p.position[:, axis] if lower else box[axis] - p.position[:, axis]
        virtual |= d_b < 2 * p.radius * (1 - prm.c_dis)
    assert (virtual & active).sum() > 50


def test_one_tree_finds_the_same_pairs():
    p, box = _cloud(1, n=1500)
    open_face = np.ones(6, bool)
    prm = _params()
    two = _reference_forces(p, box, open_face, prm)
    one = _reference_forces(p, box, open_face, prm, r_cut=None)
    assert one["n_pairs"] == two["n_pairs"] and one["n_candidates"] > two["n_candidates"]
    for name in ("acc", "tdot", "density"):
        assert np.abs(one[name] - two[name]).max() <= RTOL * np.abs(two[name]).max()


def test_reference_step_equals_kazakami_step_stages():
    """Radii, forces, the four limits and semi-implicit Euler: one step of each, same state."""
    p, box = _cloud(2)
    open_face = np.array([1, 1, 0, 1, 1, 1], bool)
    p.temperature[p.kind == FLAME] = 1500.0  # radii must follow the temperature
    t = Time()
    prm = _params(dt_max=t.dt_max, cfl=t.cfl, c_acc=t.c_acc, c_stiff=t.c_stiff)
    update_radii(p.temperature, p.mass, p.radius, p.kind, p.n, K, T_A, MASS)
    out = _kazakami_forces(p, box, open_face, prm, LINEAR)
    state = ref.ReferenceStep.from_particles(p, prm, box, open_face)  # same (binned) order
    n = p.n
    acc, tdot = out.acc[:n], out.tdot[:n]
    lim = step_limits(p, acc, out.stiffness[:n], R_AIR, t)
    dt, name = lim.binding()
    integrate(p.position, p.velocity, p.temperature, acc, tdot, p.kind, p.pending, n, dt, T_A,
              p.mass, p.radius, box, ~open_face, prm.c_int)
    rec = state.step()
    assert rec["dt_limit"] == name
    assert rec["dt"] == pytest.approx(dt, rel=RTOL)
    s = state.s
    assert np.array_equal(s["id"], p.id)
    assert np.abs(s["radius"] - p.radius).max() <= 1e-15
    for key in ("velocity", "temperature"):
        a, b = s[key], getattr(p, key)
        assert np.abs(a - b).max() <= RTOL * np.abs(b).max(), key
    assert np.abs(s["position"] - p.position).max() <= 1e-12
