"""The stiffness spectrum (`analysis/spectrum.py`): the assembled Hessian against finite
differences of the pair pass's forces, the spectrum under the step limit's scalar bound, its
edge against the integrator's, and the default `c_stiff`'s margin to it (docs/model.md,
"Step limits")."""

from __future__ import annotations

import numpy as np
import pytest

from kazakami import Simulation
from kazakami.analysis.energy import kinetic_energy
from kazakami.analysis.spectrum import stability_edge, stiffness_hessian
from kazakami.particles import WALL
from kazakami.scene import validate_scene

S = 0.2764235435025467  # lattice spacing with the paper's values (2 r_air c_dis)
CONSERVATIVE = {"c_vis": 0.0, "c_con": 0.0, "c_rad": 0.0, "c_buo": 0.0}
FACES = ("x-", "x+", "y-", "y+", "z-", "z+")


def settled_box(faces) -> tuple:
    """(scene, simulation after its first pair pass): a settled 8 x 6 x 8 spacing box,
    conservative (the pair pass's repulsion only), with no frame inside 100 s."""
    scene = validate_scene({
        "domain": {"size": [8 * S, 6 * S, 8 * S]}, "boundary": faces, "model": CONSERVATIVE,
        "scene": {"fps": 0.01, "duration": 100.0},
    })
    sim = Simulation(scene, cache_dir=False)
    sim._bin_and_pair_pass()
    return scene, sim


@pytest.fixture(scope="module")
def farfield_box():
    """Wall floor, farfield upwind faces elsewhere (the default setting)."""
    return settled_box({"setting": "upwind"})


def forces(sim) -> np.ndarray:
    sim._bin_and_pair_pass()
    n = sim.particles.n
    return sim.pair.acc[:n] * sim.particles.mass[:n, None]


def kinetic_energy_after(scene, sim, steps, dt) -> float:
    """From `sim`'s state, `steps` steps of exactly `dt` (every other limit off)."""
    fixed = scene.model_copy(update={"time": scene.time.model_copy(
        update={"dt_max": dt, "cfl": 1e9, "c_acc": 1e9, "c_stiff": 1e9})})
    arrays, meta = sim.checkpoint_state()
    run = Simulation(fixed, _state={"arrays": {k: v.copy() for k, v in arrays.items()},
                                    "meta": meta})
    for _ in range(steps):
        run.step()
    return kinetic_energy(run.particles)


def test_the_hessian_is_minus_the_slope_of_the_pair_pass_forces(farfield_box):
    """Column by column, `H` equals `-dF/dx` by central differences of the pair pass's
    forces, for particles deep inside and at the open faces (the face spring)."""
    _, sim = farfield_box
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


def test_the_spectrum_lies_under_the_scalar_bound(farfield_box):
    """`omega_max^2 <= max 2 K / m` (Gershgorin), and in the settled crystal well under it:
    about a third (docs/model.md), so the bound's `c_stiff = sqrt 2` is not the edge."""
    edge = stability_edge(farfield_box[1])
    assert 0.15 < edge.over_bound < 0.6
    assert edge.c_stiff_edge > 1.9


def test_the_spectral_edge_is_the_integrators_stability_edge():
    """In a closed box at rest (the settle's residual motion, ~1e-8), steps of 0.9 times
    `2 / omega_max` keep it at rest; 1.1 times blow it up."""
    scene, sim = settled_box(dict.fromkeys(FACES, "wall"))
    edge = stability_edge(sim)
    assert kinetic_energy_after(scene, sim, 100, 0.9 * edge.dt_edge) < 1e-5
    assert kinetic_energy_after(scene, sim, 100, 1.1 * edge.dt_edge) > 1.0


def test_the_default_stiffness_limit_keeps_a_margin_to_the_edge(farfield_box):
    """At rest in the farfield box the default `c_stiff` takes `omega_max dt` <= 1.5 (the edge
    is 2; the faces' rules bring it to ~1.7), and 300 such steps leave the box at rest."""
    scene, sim = farfield_box
    edge = stability_edge(sim)
    dt = scene.time.c_stiff * edge.dt_per_c_stiff
    assert edge.omega_max * dt <= 1.5
    assert kinetic_energy_after(scene, sim, 300, dt) < 1e-6
