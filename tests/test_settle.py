"""The atmosphere settle (SPEC §4 [choice, settle]): balance, containment, determinism, the
quiet-box property, the cache, and the minimiser's kernel against the pair pass."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from kazakami.lattice import lattice_for
from kazakami.neighbors import bin_particles
from kazakami.particles import AIR, WALL, Particles
from kazakami.physics.pair_pass import pair_pass
from kazakami.scene import validate_scene
from kazakami.settle import (
    Relaxer,
    _inputs,
    open_faces,
    pair_pass_accelerations,
    settle_atmosphere,
)
from kazakami.settle import cache as settle_cache
from kazakami.settle.packing import FCC_DENSITY, fcc_cell, fcc_positions, start_positions

S = 0.2764235435025467  # lattice spacing with the paper's values (2 r_air c_dis)


def small_scene(seed=1, **air):
    """A 10 x 6 x 10 lattice box, wall floor (y-), every other face open (outflow)."""
    return validate_scene({
        "scene": {"seed": seed},
        "domain": {"size": [9 * S, 5 * S, 9 * S]},
        "boundary": {"setting": "upwind"},
        "air": air,
    })


@pytest.fixture(scope="module")
def settled():
    scene = small_scene()
    lattice = lattice_for(scene)
    return scene, lattice, settle_atmosphere(scene, lattice, cache_dir=False)


def fresh_pair_pass_acc(air, walls, lattice, c_vis=0.0, c_con=0.0, c_int=15.0, mass=0.025):
    """Accelerations of the air from a fresh pair pass, built here from scratch."""
    r = lattice.r_air
    p = Particles(capacity=len(air) + len(walls))
    p.add(air, radius=r, mass=mass, kind=AIR)
    p.add(walls, radius=r, mass=mass, kind=WALL)
    box = np.array(lattice.size)
    grid = bin_particles(p, box, 1.5 * r)
    out = pair_pass(p, grid, box, open_faces(lattice), 0.8, c_int, c_vis, c_con, 0)
    return out.acc[: p.n][p.kind == AIR]


def run_quiet_box(air, walls, lattice, duration=2.0, c_vis=0.1, c_con=0.5, mass=0.025):
    """The full model (viscosity, conduction, repulsion, open-face support) by semi-implicit
    Euler, with wall safety and outflow, no inflow. Returns (air particles lost, largest speed)."""
    r = lattice.r_air
    box = np.array(lattice.size)
    of = open_faces(lattice)
    p = Particles(capacity=len(air) + len(walls))
    p.add(air, radius=r, mass=mass, kind=AIR)
    p.add(walls, radius=r, mass=mass, kind=WALL)
    n0, t, vmax, out = len(air), 0.0, 0.0, None
    while t < duration - 1e-12:
        grid = bin_particles(p, box, 1.5 * r)
        out = pair_pass(p, grid, box, of, 0.8, 15.0, c_vis, c_con, 0, out=out)
        fl = p.kind != WALL
        dt = min(1.0 / 60.0, 0.5 * math.sqrt(mass / out.stiffness[: p.n][fl].max()), duration - t)
        p.velocity[fl] += out.acc[: p.n][fl] * dt
        p.position[fl] += p.velocity[fl] * dt
        for face in np.flatnonzero(~of):  # wall safety: back on the plane, normal reflected
            axis = face // 2
            x = p.position[:, axis]
            crossed = fl & ((x < 0.0) if face % 2 == 0 else (x > box[axis]))
            p.position[crossed, axis] = 0.0 if face % 2 == 0 else box[axis]
            p.velocity[crossed, axis] *= -1.0
        gone = np.zeros(p.n, bool)
        for face in np.flatnonzero(of):  # outflow
            axis = face // 2
            d_b = p.position[:, axis] if face % 2 == 0 else box[axis] - p.position[:, axis]
            gone |= fl & (d_b < -r)
        p.remove(gone)
        fl = p.kind != WALL
        vmax = max(vmax, float(np.linalg.norm(p.velocity[fl], axis=1).max()))
        t += dt
    return n0 - int(np.count_nonzero(p.kind != WALL)), vmax


# -- the minimiser's kernel ---------------------------------------------------------------------
@pytest.mark.parametrize("weight", ["linear", "mps"])
def test_kernel_matches_pair_pass(weight):
    lattice = lattice_for(small_scene())
    air, walls = lattice.positions()
    rng = np.random.default_rng(3)
    x = air + rng.normal(size=air.shape) * 0.1 * S
    x[:20] = rng.uniform(-0.15, 0.15, (20, 3)) + x[:20]  # some outside the open faces
    box = np.array(lattice.size)
    of = open_faces(lattice)
    relaxer = Relaxer(lattice.r_air, 0.025, 0.8, 15.0, weight, box, of, fixed=walls)
    mine = relaxer.accelerations(x)
    ref = pair_pass_accelerations(x, walls, lattice.r_air, 0.025, 288.0, box, of, 0.8, 15.0, weight)
    assert np.abs(ref).max() > 1.0
    np.testing.assert_allclose(mine, ref, rtol=0, atol=1e-9 * np.abs(ref).max())


def test_kernel_periodic_ghosts_match_explicit_images():
    r = lattice_for(small_scene()).r_air
    box = np.array([2.0, 1.5, 1.8])
    rng = np.random.default_rng(4)
    x = rng.uniform(0, 1, (400, 3)) * box
    fixed = rng.uniform(0, 1, (30, 3)) * box * np.array([1, 0.2, 1])
    of = [False, False, True, True, False, False]  # x and z periodic, y open
    relaxer = Relaxer(r, 0.025, 0.8, 15.0, "linear", box, of, periodic=(True, False, True),
                      fixed=fixed)
    mine = relaxer.accelerations(x)
    images = [np.concatenate([x, fixed]) + np.array([i * box[0], 0, k * box[2]])
              for i in (-1, 0, 1) for k in (-1, 0, 1) if (i, k) != (0, 0)]
    others = np.concatenate([fixed, *images])
    ref = pair_pass_accelerations(x, others, r, 0.025, 288.0, box, of, 0.8, 15.0, "linear",
                                  periodic=(True, False, True))
    np.testing.assert_allclose(mine, ref, rtol=0, atol=1e-9 * np.abs(ref).max())


def test_lone_particle_comes_to_rest_at_the_edge_of_the_support():
    """Outside an open face the support pushes with a constant force; it fades to nothing at
    d_b = 2 r (1 - c_dis) inside, just past which a lone particle comes to rest (SPEC §5)."""
    r = lattice_for(small_scene()).r_air
    box = np.array([3.0, 3.0, 3.0])
    relaxer = Relaxer(r, 0.025, 0.8, 15.0, "linear", box, [True] * 6)
    res = relaxer.relax(np.array([[-0.5 * r, 1.5, 1.5]]), 0.01)
    assert res.converged and len(res.x) == 1
    edge = 2 * r * (1 - 0.8)
    assert edge - 1e-3 < res.x[0, 0] < edge + 0.02


def test_outflow_deletes_particles_pushed_out():
    """A particle squeezed out of an open face by more than r is deleted during the minimisation."""
    r = lattice_for(small_scene()).r_air
    box = np.array([3.0, 3.0, 3.0])
    x = np.array([[0.0, 1.5, 1.5], [0.02, 1.5, 1.5]])  # nearly on top of each other at x-
    fixed = np.array([[0.3, 1.5, 1.5]])  # a fixed particle pushing them out
    relaxer = Relaxer(r, 0.025, 0.8, 15.0, "linear", box, [True] + [False] * 5, fixed=fixed)
    res = relaxer.relax(x, 0.01)
    assert res.converged
    assert len(res.x) < 2


# -- the settle -----------------------------------------------------------------------------
def test_settled_air_is_balanced(settled):
    scene, lattice, res = settled
    assert res.iterations > 0 and res.max_acceleration < scene.air.settle_tolerance
    air, walls = res.air_position, res.wall_position
    acc = fresh_pair_pass_acc(air, walls, lattice)
    assert np.linalg.norm(acc, axis=1).max() < scene.air.settle_tolerance
    # and the lattice it started from was not: the test can fail
    lat_air, _ = lattice.positions()
    jiggled = lat_air + np.random.default_rng(0).uniform(-1, 1, lat_air.shape) * 1e-3 * S
    assert np.linalg.norm(fresh_pair_pass_acc(jiggled, walls, lattice), axis=1).max() > 0.1


def test_settled_air_stays_in_the_box(settled):
    _scene, lattice, res = settled
    x = res.air_position
    box = np.array(lattice.size)
    r = lattice.r_air
    for face, is_open in enumerate(open_faces(lattice)):
        axis = face // 2
        d_b = x[:, axis] if face % 2 == 0 else box[axis] - x[:, axis]
        assert d_b.min() >= (-r if is_open else 0.0)
    np.testing.assert_array_equal(res.wall_position, lattice.positions()[1])


def test_settle_removes_a_few_percent(settled):
    """The settled packing is less dense than the lattice: some air leaves (SPEC §4)."""
    _, lattice, res = settled
    n_lattice = lattice.counts()[0]
    assert res.lattice_air == n_lattice
    assert res.removed == n_lattice - len(res.air_position)
    assert 0.03 * n_lattice < res.removed < 0.2 * n_lattice


def test_settle_is_deterministic(settled):
    scene, lattice, res = settled
    again = settle_atmosphere(scene, lattice, cache_dir=False)
    np.testing.assert_array_equal(again.air_position, res.air_position)
    other = settle_atmosphere(small_scene(seed=2), lattice, cache_dir=False)
    assert other.air_position.shape != res.air_position.shape or \
        not np.array_equal(other.air_position, res.air_position)


def test_settle_does_not_depend_on_the_thread_count():
    """Every sum is taken in fixed blocks, so a cached settle is valid on any machine."""
    import numba

    scene = small_scene(seed=3)
    lattice = lattice_for(scene)
    threads = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = settle_atmosphere(scene, lattice, cache_dir=False)
    finally:
        numba.set_num_threads(threads)
    many = settle_atmosphere(scene, lattice, cache_dir=False)
    np.testing.assert_array_equal(one.air_position, many.air_position)


def test_periodic_faces_are_open_during_the_settle():
    scene = validate_scene({"domain": {"size": [9 * S, 5 * S, 9 * S]},
                            "boundary": {"setting": "periodic"}})
    lattice = lattice_for(scene)
    assert list(open_faces(lattice)) == [True, True, False, True, True, True]
    res = settle_atmosphere(scene, lattice, cache_dir=False)
    assert res.removed > 0 and res.max_acceleration < scene.air.settle_tolerance
    x, box, r = res.air_position, np.array(lattice.size), lattice.r_air
    assert x[:, [0, 2]].min() >= -r and (box[[0, 2]] - x[:, [0, 2]]).min() >= -r


def test_settle_none_returns_the_lattice():
    scene = small_scene(settle="none")
    lattice = lattice_for(scene)
    res = settle_atmosphere(scene, lattice, cache_dir=False)
    air, _walls = lattice.positions()
    np.testing.assert_array_equal(res.air_position, air)
    assert res.iterations == 0 and res.removed == 0 and not res.cached


# -- the quiet box ------------------------------------------------------------------------------
def test_settled_box_stays_quiet(settled):
    """Full model for 2 s: under 1% of the air leaves and the largest speed stays below 0.1."""
    _, lattice, res = settled
    lost, vmax = run_quiet_box(res.air_position, res.wall_position, lattice)
    assert lost < 0.01 * len(res.air_position)
    assert vmax < 0.1


def test_raw_lattice_melts():
    """Without the settle, a perturbation of 1e-9 spacings grows and melts the lattice (SPEC §4)."""
    lattice = lattice_for(small_scene())
    air, walls = lattice.positions()
    air = air + np.random.default_rng(1).uniform(-1, 1, air.shape) * 1e-9 * S
    lost, vmax = run_quiet_box(air, walls, lattice)
    assert vmax > 0.1 or lost >= 0.01 * len(air)


# -- the FCC start (air.packing = "fcc", the default) ---------------------------------------------
def test_fcc_start_is_a_face_centred_cubic_crystal_on_the_faces():
    lattice = lattice_for(small_scene())
    x = fcc_positions(lattice)
    box = np.array(lattice.size)
    a = fcc_cell(S)
    assert len(x) / np.prod(box) * S ** 3 == pytest.approx(FCC_DENSITY, rel=0.25)
    # a layer on every open face, none on the wall floor (y-), which holds the wall particles
    for axis in (0, 1, 2):
        assert np.isclose(x[:, axis].max(), box[axis])
    assert np.isclose(x[:, 0].min(), 0.0) and np.isclose(x[:, 2].min(), 0.0)
    assert x[:, 1].min() > 0.4 * a
    # twelve nearest neighbours at a / sqrt(2) (each axis stretched by under half a layer)
    d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    np.fill_diagonal(d, np.inf)
    inner = np.all((x > 0.6 * a) & (x < box - 0.6 * a), axis=1)
    assert inner.sum() > 20
    near = d[inner] < 0.85 * a
    assert np.all(near.sum(axis=1) == 12)
    assert np.allclose(d[inner][near], a / np.sqrt(2), rtol=0.1)


def test_fcc_crystal_is_an_equilibrium_away_from_the_faces():
    """A perfect (uniformly stretched) Bravais crystal: every interior site is a centre of
    symmetry. Unlike the §4 lattice it is also stable; the quiet box below shows that."""
    lattice = lattice_for(small_scene())
    x, (_, walls) = fcc_positions(lattice), lattice.positions()
    box = np.array(lattice.size)
    acc = pair_pass_accelerations(x, walls, lattice.r_air, 0.025, 288.0, box,
                                  open_faces(lattice), 0.8, 15.0, "linear")  # in input order
    acc = np.linalg.norm(acc, axis=1)
    a = fcc_cell(S)
    inner = np.all((x > 1.1 * a) & (x < box - 1.1 * a), axis=1)
    assert inner.sum() > 10
    assert acc[inner].max() < 1e-9 and acc.max() > 10.0  # the faces are not in balance


@pytest.fixture(scope="module")
def settled_from_lattice():
    scene = small_scene(packing="disordered")
    lattice = lattice_for(scene)
    return scene, lattice, settle_atmosphere(scene, lattice, cache_dir=False)


def test_settle_from_the_lattice_is_balanced_quiet_and_dearer(settled_from_lattice, settled):
    """`packing = "disordered"`: the §4 lattice melts first, then locks (SPEC §4)."""
    scene, lattice, res = settled_from_lattice
    acc = fresh_pair_pass_acc(res.air_position, res.wall_position, lattice)
    assert np.linalg.norm(acc, axis=1).max() < scene.air.settle_tolerance
    lost, vmax = run_quiet_box(res.air_position, res.wall_position, lattice)
    assert lost < 0.01 * len(res.air_position) and vmax < 0.1
    # measured 201 (crystal) against 876 here, 258 against 10,768 for the Fig. 9 (a) domain
    # (benchmarks/settle_time.py)
    assert settled[2].iterations < res.iterations / 3
    assert res.removed == lattice.counts()[0] - len(res.air_position) > 0


def test_packing_is_part_of_the_cache_key():
    lattice = lattice_for(small_scene())
    assert _inputs(small_scene(), lattice) != _inputs(small_scene(packing="disordered"), lattice)
    with pytest.raises(ValueError, match=r"air.packing"):
        start_positions("hcp", lattice)


# -- the cache ---------------------------------------------------------------------------------
def test_cache_hit_miss_and_invalidation(tmp_path, settled):
    scene, lattice, res = settled
    t = time.perf_counter()
    first = settle_atmosphere(scene, lattice, cache_dir=tmp_path)
    t_first = time.perf_counter() - t
    assert not first.cached and first.cache_path is not None
    files = list(tmp_path.glob("*.npz"))
    assert len(files) == 1 and not list(tmp_path.glob("*.tmp"))
    np.testing.assert_array_equal(first.air_position, res.air_position)

    t = time.perf_counter()
    second = settle_atmosphere(scene, lattice, cache_dir=tmp_path)
    t_second = time.perf_counter() - t
    assert second.cached
    np.testing.assert_array_equal(second.air_position, first.air_position)
    np.testing.assert_array_equal(second.wall_position, first.wall_position)
    assert (second.iterations, second.removed) == (first.iterations, first.removed)
    assert t_second < 0.5 * t_first

    for changed in (small_scene(seed=7), small_scene(settle_tolerance=0.02),
                    small_scene(perturbation=2e-3)):
        assert not settle_atmosphere(changed, lattice_for(changed), cache_dir=tmp_path).cached
    assert len(list(tmp_path.glob("*.npz"))) == 4


def test_cache_ignores_a_broken_file_and_can_be_disabled(tmp_path, monkeypatch, settled):
    scene, lattice, res = settled
    path = settle_cache.path_for(tmp_path, _inputs(scene, lattice))
    path.write_bytes(b"not an npz file")
    got = settle_atmosphere(scene, lattice, cache_dir=tmp_path)
    assert not got.cached
    np.testing.assert_array_equal(got.air_position, res.air_position)
    assert settle_atmosphere(scene, lattice, cache_dir=tmp_path).cached  # rewritten

    default = tmp_path / "default"
    monkeypatch.setenv("KAZAKAMI_CACHE", str(default))
    assert not settle_atmosphere(scene, lattice, cache_dir=False).cached
    assert not default.exists()
    assert not settle_atmosphere(scene, lattice).cached  # cache_dir=None: the default folder
    assert len(list(default.glob("*.npz"))) == 1


def test_default_cache_dir_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("KAZAKAMI_CACHE", str(tmp_path / "c"))
    assert settle_cache.default_cache_dir() == tmp_path / "c"
    monkeypatch.delenv("KAZAKAMI_CACHE")
    assert settle_cache.default_cache_dir().parts[-3:] == (".cache", "kazakami", "settled")
