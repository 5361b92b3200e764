"""The adaptive step (SPEC §3): each limit against a brute-force value of its formula, and the
default constants against the stability they were chosen for (docs/model.md, "Step limits":
energy drift of a conservative closed box, `benchmarks/step_stability.py`)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from kazakami import Simulation
from kazakami.analysis.energy import kinetic_energy, mechanical_energy
from kazakami.particles import WALL
from kazakami.scene import validate_scene
from kazakami.timestep import step_limits

FACES = ("x-", "x+", "y-", "y+", "z-", "z+")
CONSERVATIVE = {"c_vis": 0.0, "c_con": 0.0, "c_rad": 0.0, "c_buo": 0.0}


def closed_box(side=3.3, explosion=None, **time):
    """A box with six wall faces, the lattice at rest (no settle), optionally one explosion."""
    return validate_scene({
        "domain": {"size": [side] * 3}, "boundary": dict.fromkeys(FACES, "wall"),
        "air": {"settle": "none", "jitter": 0.0}, "model": CONSERVATIVE, "time": time,
        "scene": {"duration": 10.0, "fps": 10.0},
        "explosion": [explosion] if explosion else [],
    })


def brute_force_limits(sim) -> dict[str, float]:
    """SPEC §3's four limits from the state, with every pair found by a k-d tree (linear
    weight: `K_i = sum_j c_int / (r_i + r_j)` over the j within `r_i + r_j`)."""
    p, t = sim.particles, sim.scene.time
    n = p.n
    pos, r, m = p.position[:n], p.radius[:n], p.mass[:n]
    fluid = p.kind[:n] != WALL
    pairs = cKDTree(pos).query_pairs(2.0 * float(r.max()), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    R = r[i] + r[j]
    near = np.linalg.norm(pos[i] - pos[j], axis=1) < R
    K = np.zeros(n)
    np.add.at(K, i[near], sim.scene.model.c_int / R[near])
    np.add.at(K, j[near], sim.scene.model.c_int / R[near])
    moving = fluid & ~p.pending[:n]
    acc = sim.pair.acc[:n]
    a_max = np.linalg.norm(acc[moving], axis=1).max()
    v_max = np.linalg.norm(p.velocity[:n][fluid], axis=1).max()
    stiff = moving & (K > 0)
    return {
        "speed": t.cfl * sim.r_air / v_max if v_max > 0 else math.inf,
        "acceleration": t.c_acc * math.sqrt(sim.r_air / a_max) if a_max > 0 else math.inf,
        "stiffness": t.c_stiff * math.sqrt((m[stiff] / K[stiff]).min()),
    }


def test_the_resting_lattice_is_limited_by_its_stiffness_alone():
    """At rest only the stiffness limit binds: `c_stiff sqrt(m / K)` of the lattice, 9.8 ms
    times c_stiff (SPEC §3), under `dt_max`; speed and acceleration do not bind."""
    sim = Simulation(closed_box())
    rec = sim.step()
    want = brute_force_limits(sim)
    assert rec.v_max < 1e-9 and want["speed"] > 1e3 * rec.dt  # rounding only: it stays at rest
    assert rec.dt_limit == "stiffness"
    assert rec.dt == pytest.approx(want["stiffness"], rel=1e-12)
    lattice = rec.dt / sim.scene.time.c_stiff
    assert lattice == pytest.approx(0.0098, abs=0.0002)  # SPEC §3's sqrt(m/K) of the lattice
    assert rec.dt < sim.scene.time.dt_max


BLAST = {"position": [1.65, 1.65, 1.65], "radius": 0.5, "count": 120, "duration": 0.1,
         "velocity": [5.0, 0.0, 0.0], "mode": "insert"}


def test_in_a_blast_every_limit_is_its_formula():
    sim = Simulation(closed_box(explosion=BLAST))
    while sim.time < 0.05:
        sim.step()
    sim._update_radii()  # stages 2-5 of the next step, as `step` runs them
    sim._bin_and_pair_pass()
    acc, _ = sim._particle_terms()
    p = sim.particles
    limits = step_limits(p, acc, sim.pair.stiffness[: p.n], sim.r_air, sim.scene.time)
    want = brute_force_limits(sim)
    assert want["speed"] < want["stiffness"]  # the flames move: the speed limit takes part
    for name, value in want.items():
        assert getattr(limits, name) == pytest.approx(value, rel=1e-9), name


def energy_drift(state, scene, duration, **limits) -> tuple[float, int]:
    """Largest `|E(t) - E(0)|` / E_kin(0) over `duration` from `state`, and the steps taken,
    with the `[time]` constants `limits` (the others switched off)."""
    off = {"dt_max": 1.0, "cfl": 1e9, "c_acc": 1e9, "c_stiff": 1e9}
    scene = scene.model_copy(update={"time": scene.time.model_copy(update=off | limits)})
    sim = Simulation(scene, _state=state)
    e_kin0, e0 = kinetic_energy(sim.particles), mechanical_energy(sim)
    t_end, drift, steps = sim.time + duration, 0.0, 0
    while sim.time < t_end and drift < 10.0:
        sim.step()
        steps += 1
        drift = max(drift, abs(mechanical_energy(sim) - e0) / e_kin0)
    return drift, steps


@pytest.fixture(scope="module")
def fireball():
    """`benchmarks/step_stability.py`'s setting, smaller: a conservative closed box whose
    centre has ignited 200 flames (0.3 s), as (scene, a fresh copy of its state)."""
    scene = closed_box(side=4.2, explosion={"position": [2.1, 2.1, 2.1], "radius": 0.5,
                                            "count": 200, "duration": 0.1})
    sim = Simulation(scene)
    while sim.time < 0.3:
        sim.step()
    arrays, meta = sim.checkpoint_state()
    return scene, lambda: {"arrays": {k: v.copy() for k, v in arrays.items()}, "meta": meta}


def test_the_default_stiffness_limit_keeps_the_energy_and_twice_it_does_not(fireball):
    """Below its stability limit semi-implicit Euler keeps the energy within a bounded error;
    at twice the default `c_stiff`, past the spectral edge (~2.5), it does not (docs/model.md,
    "Step limits")."""
    scene, state = fireball
    default = scene.time.c_stiff
    kept, _ = energy_drift(state(), scene, 0.4, c_stiff=default)
    lost, _ = energy_drift(state(), scene, 0.4, c_stiff=2.0 * default)
    assert kept < 0.12
    assert lost > 5.0 * kept


def test_the_default_limits_together_keep_the_energy(fireball):
    scene, state = fireball
    t = scene.time
    kept, _ = energy_drift(state(), scene, 0.4, c_stiff=t.c_stiff, cfl=t.cfl, c_acc=t.c_acc,
                           dt_max=t.dt_max)
    assert kept < 0.12


def test_the_logged_wall_impulse_is_the_gas_momentum_change():
    """Repulsion between fluid particles cancels pair by pair, so in a closed box without
    viscosity or buoyancy one step changes the gas's momentum by exactly what the walls gave
    it: their neighbours' repulsion plus the wall support, which the step record logs."""
    walls = dict.fromkeys(("x-", "x+", "y-", "y+", "z-", "z+"), "wall")
    scene = validate_scene({"domain": {"size": [3.0, 3.0, 3.0]}, "boundary": walls,
                            "air": {"settle": "none"}, "model": {"c_vis": 0.0, "c_buo": 0.0},
                            "scene": {"duration": 1.0}})
    sim = Simulation(scene)
    p = sim.particles
    fluid = p.kind != WALL
    rng = np.random.default_rng(5)
    p.velocity[fluid] = rng.normal(0.0, 2.0, (int(fluid.sum()), 3))
    p.velocity[fluid, 1] -= 3.0  # pressed onto the floor: the walls must push
    for _ in range(3):
        before = (p.mass[:, None] * p.velocity)[p.kind != WALL].sum(axis=0)
        rec = sim.step()
        after = (p.mass[:, None] * p.velocity)[p.kind != WALL].sum(axis=0)
        assert abs(rec.wall_impulse[1]) > 1e-3  # the test sees a real push
        np.testing.assert_allclose(after - before, rec.wall_impulse, atol=1e-9 * abs(before).max())
