"""The cell-list pair pass against the all-pairs reference (tests/reference.py)."""

import numpy as np
import pytest
from reference import pair_pass_reference

from kazakami.neighbors import bin_particles, radius_maxima
from kazakami.particles import Particles
from kazakami.physics.pair_pass import pair_pass
from kazakami.physics.terms import LINEAR, MPS

R_AIR = 0.172765


def _cloud(seed, n=700):
    rng = np.random.default_rng(seed)
    box = np.array([3.0, 2.0, 2.5])
    p = Particles()
    radius = rng.choice([R_AIR, 1.05 * R_AIR, 1.4 * R_AIR, 1.84 * R_AIR], n)  # air to 1800 K flames
    p.add(rng.uniform(-0.3, 1.1, (n, 3)) * box, velocity=rng.normal(size=(n, 3)),
          temperature=rng.uniform(288, 1800, n), mass=0.025, radius=radius,
          kind=rng.choice([0, 1, 2], n, p=[0.6, 0.3, 0.1]).astype(np.uint8),
          pending=rng.random(n) < 0.1)
    return p, box


def _assert_equals_all_pairs(p, box, open_face, wkind, rtol=1e-10):
    """The pair pass on `p` (binned here) against the all-pairs reference, every output and
    the walls' total force; returns the reference."""
    grid = bin_particles(p, box, 1.1 * R_AIR)
    out = pair_pass(p, grid, box, open_face, 0.8, 15.0, 0.1, 0.5, wkind)
    ref = pair_pass_reference(p.position, p.velocity, p.temperature, p.mass, p.radius, p.kind,
                              p.pending, box, open_face, 0.8, 15.0, 0.1, 0.5, mps=wkind == MPS)
    for name, expected in ref.items():
        got = np.asarray(out.wall_force) if name == "wall_force" else getattr(out, name)[: p.n]
        scale = max(1.0, np.abs(expected).max())
        assert np.abs(got - expected).max() <= rtol * scale, name
    return grid, ref


@pytest.mark.parametrize("faces", [[1, 1, 0, 1, 1, 0], [0, 0, 0, 0, 0, 0], [1, 1, 1, 1, 1, 1]],
                         ids=["open-sides", "walls", "open"])
@pytest.mark.parametrize("wkind", [LINEAR, MPS], ids=["linear", "mps"])
@pytest.mark.parametrize("seed", [0, 1])
def test_cell_list_equals_all_pairs(seed, wkind, faces):
    p, box = _cloud(seed)
    grid, ref = _assert_equals_all_pairs(p, box, np.array(faces, bool), wkind)
    assert grid.has_large and 0 < grid.n_small < p.n
    assert (ref["density"] > 0).sum() > 0.5 * p.n  # the cloud really has neighbours
    assert np.abs(ref["wall_force"]).max() > 0  # and wall neighbours


@pytest.mark.parametrize("wkind", [LINEAR, MPS], ids=["linear", "mps"])
def test_crowded_cells_and_particles_outside_the_grid_equal_all_pairs(wkind):
    """The kernel's windows (a block of rows of one cell against the candidates of the lines
    around it, gathered once) where cells hold many rows, large rows crowd one coarse cell,
    and rows lie beyond the faces and beyond the grid's pad (clamped into its edge cells), as
    pending inflow outside a periodic face does: x periodic (open to the kernel), y and z
    walls."""
    rng = np.random.default_rng(11)
    box = np.array([2.0, 1.5, 1.5])
    n = 600
    pos = np.concatenate([
        rng.normal([1.0, 0.75, 0.75], 0.12, (250, 3)),  # a crowded clump, many rows per cell
        rng.uniform(0.0, 1.0, (250, 3)) * box,
        rng.uniform([-1.2, 0.0, 0.0], [0.1, 1.5, 1.5], (50, 3)),  # beyond x-, past the pad
        rng.uniform([1.9, -0.2, 1.4], [3.1, 0.2, 2.4], (50, 3)),  # beyond x+, y- and z+
    ])
    radius = np.where(rng.random(n) < 0.25, rng.choice([1.4, 1.84], n), 1.0) * R_AIR
    kind = rng.choice([0, 1, 2], n, p=[0.5, 0.3, 0.2]).astype(np.uint8)
    p = Particles()
    p.add(pos, velocity=rng.normal(size=(n, 3)), temperature=rng.uniform(288, 1800, n),
          mass=0.025, radius=radius, kind=kind, pending=(rng.random(n) < 0.1) | (pos[:, 0] < 0))
    grid, ref = _assert_equals_all_pairs(p, box, np.array([1, 1, 0, 0, 0, 0], bool), wkind)
    assert grid.has_large
    assert np.diff(grid.start).max() >= 8  # really crowded
    assert (ref["density"] > 0).sum() > 0.5 * p.n


def test_binning_keeps_particles_and_ids():
    p, box = _cloud(3)
    ids = np.sort(p.id.copy())
    state = {k: v.copy() for k, v in p.arrays().items()}
    grid = bin_particles(p, box, 1.1 * R_AIR)
    assert np.array_equal(np.sort(p.id), ids)
    order = np.argsort(state["id"])
    back = np.argsort(p.id)
    assert np.array_equal(p.position[back], state["position"][order])
    assert grid.start[-1] == grid.n_small and grid.cstart[-1] == p.n


@pytest.mark.parametrize("wkind", [LINEAR, MPS], ids=["linear", "mps"])
def test_pair_pass_does_not_depend_on_the_thread_count(wkind):
    """Each pair is added to both its rows, by columns of cells that never share a row within
    one parallel loop: one thread and two give the same bits (a race would not), the walls'
    total force included."""
    import numba

    p, box = _cloud(4, n=1500)
    open_face = np.array([1, 1, 0, 1, 1, 0], bool)
    grid = bin_particles(p, box, 1.1 * R_AIR)
    assert grid.dims[0] >= 8 and grid.cdims[0] >= 6  # several columns and slabs per parity
    names = ("acc", "u_avg", "density", "stiffness", "tdot")
    threads = numba.get_num_threads()
    runs = []
    try:
        for t in (1, min(2, numba.config.NUMBA_NUM_THREADS), 1):
            numba.set_num_threads(t)
            out = pair_pass(p, grid, box, open_face, 0.8, 15.0, 0.1, 0.5, wkind)
            runs.append({k: getattr(out, k)[: p.n].copy() for k in names}
                        | {"wall_force": np.array(out.wall_force)})
    finally:
        numba.set_num_threads(threads)
    for run in runs[1:]:
        for name, expected in runs[0].items():
            assert np.array_equal(run[name], expected), name


@pytest.mark.parametrize("wkind", [LINEAR, MPS], ids=["linear", "mps"])
def test_pairs_at_the_edge_of_reach_far_from_the_origin_are_all_found(wkind):
    """Pairs a hair inside their reach, far from the origin (where float32 steps would be 1e4
    times wider than that hair: a guard for any first test in lower precision), must all be
    found, and those a hair outside none. The stiffness counts them (|dw/dd| is not 0 at the
    edge, unlike the weight)."""
    rng = np.random.default_rng(7)
    box = np.array([120.0, 40.0, 40.0])
    centres = np.stack(np.meshgrid(np.arange(60.0, 118.0, 2.0), np.arange(21.0, 39.0, 2.0),
                                   np.arange(21.0, 39.0, 2.0), indexing="ij"), -1).reshape(-1, 3)
    n = len(centres)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    r_a = R_AIR * np.where(rng.random(n) < 0.3, 1.84, 1.0)  # some pairs with a flame
    r_b = np.full(n, R_AIR)
    inside = rng.random(n) < 0.5
    d = (r_a + r_b) * np.where(inside, 1.0 - 1e-9, 1.0 + 1e-9)
    p = Particles()
    for pos, r in ((centres - 0.5 * d[:, None] * u, r_a), (centres + 0.5 * d[:, None] * u, r_b)):
        p.add(pos, temperature=300.0, mass=0.025, radius=r)
    open_face = np.zeros(6, bool)
    grid = bin_particles(p, box, 1.1 * R_AIR)
    out = pair_pass(p, grid, box, open_face, 0.8, 15.0, 0.1, 0.5, wkind)
    ref = pair_pass_reference(p.position, p.velocity, p.temperature, p.mass, p.radius, p.kind,
                              p.pending, box, open_face, 0.8, 15.0, 0.1, 0.5, mps=wkind == MPS)
    found = out.stiffness[: p.n] > 0
    assert found.sum() == 2 * inside.sum()
    assert np.array_equal(found, ref["stiffness"] > 0)
    np.testing.assert_allclose(out.stiffness[: p.n], ref["stiffness"], rtol=1e-12)


def test_radius_maxima_are_numpys():
    r = np.random.default_rng(3).choice([R_AIR, 1.05 * R_AIR, 1.3 * R_AIR, 1.84 * R_AIR], 5000)
    cut = 1.1 * R_AIR
    assert radius_maxima(r, len(r), cut) == (r[r <= cut].max(), r[r > cut].max())
    assert radius_maxima(r, 0, cut) == (-np.inf, -np.inf)
    small = np.full(100, R_AIR)
    assert radius_maxima(small, 100, cut) == (R_AIR, -np.inf)
