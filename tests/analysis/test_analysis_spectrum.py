"""The stiffness spectrum (`analysis/spectrum.py`): the assembled Hessian against finite
differences of the pair pass's forces, and the spectrum under the step limit's scalar bound."""

from __future__ import annotations

import numpy as np
import pytest

from kazakami import Simulation
from kazakami.analysis.spectrum import stability_edge, stiffness_hessian
from kazakami.particles import WALL
from kazakami.scene import validate_scene

S = 0.2764235435025467  # lattice spacing with the paper's values (2 r_air c_dis)


@pytest.fixture(scope="module")
def settled_box():
    """A settled 8 x 6 x 8 spacing box: wall floor, four open sides and top (outflow), with
    the forces of the pair pass only (viscosity and conduction off)."""
    scene = validate_scene({
        "domain": {"size": [8 * S, 6 * S, 8 * S]}, "boundary": {"setting": "upwind"},
        "model": {"c_vis": 0.0, "c_con": 0.0, "c_rad": 0.0, "c_buo": 0.0},
    })
    sim = Simulation(scene, cache_dir=False)
    sim._bin_and_pair_pass()
    return sim


def forces(sim) -> np.ndarray:
    sim._bin_and_pair_pass()
    n = sim.particles.n
    return sim.pair.acc[:n] * sim.particles.mass[:n, None]


def test_the_hessian_is_minus_the_slope_of_the_pair_pass_forces(settled_box):
    """Column by column, `H` equals `-dF/dx` by central differences of the pair pass's
    forces, for particles deep inside and at the open faces (the face spring)."""
    sim = settled_box
    p = sim.particles
    H, _, _ = stiffness_hessian(sim)
    H = H.tocsc()
    n = p.n
    moving = np.flatnonzero(p.kind[:n] != WALL)
    box = sim.box
    x = p.position[moving]
    near_face = np.flatnonzero(np.minimum(x[:, 0], box[0] - x[:, 0]) < 0.3 * S)
    deep = np.flatnonzero(np.all((x > 2 * S) & (x < box - 2 * S), axis=1))
    assert near_face.size and deep.size
    h = 1e-6 * S
    for col in (int(near_face[0]), int(deep[0])):
        for axis in range(3):
            keep = p.position[moving[col], axis]
            p.position[moving[col], axis] = keep + h
            plus = forces(sim)[moving]
            p.position[moving[col], axis] = keep - h
            minus = forces(sim)[moving]
            p.position[moving[col], axis] = keep
            numeric = -(plus - minus).ravel() / (2 * h)
            exact = H[:, 3 * col + axis].toarray().ravel()
            scale = np.abs(exact).max()
            assert scale > 0
            np.testing.assert_allclose(numeric, exact, atol=1e-5 * scale)


def test_the_spectrum_lies_under_the_scalar_bound(settled_box):
    """`omega_max^2 <= max 2 K / m` (Gershgorin), and in the settled crystal well under it:
    about a third (docs/model.md), so the bound's `c_stiff = sqrt 2` is not the edge."""
    edge = stability_edge(settled_box)
    assert 0.15 < edge.over_bound < 0.6
    assert edge.c_stiff_edge > 1.9
