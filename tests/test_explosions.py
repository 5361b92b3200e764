"""Explosion sources: the ignition emission (no blast), the insertion it replaced, exact counts."""

import numpy as np
import pytest

from kazakami.explosions import FlameSource, nearest_air
from kazakami.particles import AIR, FLAME, WALL, Particles
from kazakami.physics.terms import radius_from_temperature
from kazakami.scene import validate_scene
from kazakami.simulation import Simulation

OPEN_FLOOR = {"y-": "wall", **dict.fromkeys(["x-", "x+", "y+", "z-", "z+"], "outflow")}


def _scene(mode, count=300, ignition_time=0.05, duration=0.2, settle="fire", velocity=(4, 0, 0)):
    return validate_scene({
        "domain": {"size": [4.0, 3.0, 4.0]}, "boundary": OPEN_FLOOR,
        "air": {"settle": settle}, "model": {"c_buo": 0.0},
        "explosion": [{"position": [2.0, 1.2, 2.0], "radius": 0.5, "count": count,
                       "duration": duration, "mode": mode, "ignition_time": ignition_time,
                       "velocity": list(velocity)}]})


def _deepest_overlap(p, rows):
    """Largest weight `1 - d / (r_i + r_j)` between each row of `rows` and any other particle."""
    deepest = 0.0
    for i in rows:
        d = np.linalg.norm(p.position - p.position[i], axis=1)
        w = 1.0 - d / (p.radius + p.radius[i])
        w[i] = -np.inf
        deepest = max(deepest, float(w.max()))
    return deepest


def test_nearest_air_matches_a_sort():
    rng = np.random.default_rng(1)
    p = Particles(capacity=500)
    kind = rng.choice([AIR, FLAME, WALL], 500).astype(np.uint8)
    p.add(rng.uniform(0, 3, (500, 3)), kind=kind, pending=rng.random(500) < 0.1)
    centre = np.array([1.0, 2.0, 1.5])
    ok = np.flatnonzero((p.kind == AIR) & ~p.pending)
    d = np.linalg.norm(p.position[ok] - centre, axis=1)
    np.testing.assert_array_equal(nearest_air(p, centre, 37), ok[np.argsort(d, kind="stable")[:37]])
    assert len(nearest_air(p, centre, 10_000)) == len(ok)  # no more than there is


def test_ignition_takes_the_place_of_air_without_a_blast():
    """Each new flame replaces the air nearest the source and starts at its size, so it sits no
    deeper in any neighbour's range than the atmosphere's own overlap; inserted flames do."""
    results = {}
    for mode in ("ignite", "insert"):
        sim = Simulation(_scene(mode))
        p = sim.particles
        air = np.flatnonzero(p.kind == AIR)
        rest = _deepest_overlap(p, air)
        n_fluid = int(np.count_nonzero(p.kind != WALL))
        ids = set(p.id[p.kind == AIR])
        sim.time = 0.05  # a quarter of the window is due: 75 flames
        made = sim.sources[0].emit(p, sim.time, sim.rng, sim.scene.model.k)
        flames = np.flatnonzero(p.kind == FLAME)
        assert made == len(flames) == 75
        results[mode] = (rest, _deepest_overlap(p, flames))
        if mode == "ignite":
            assert int(np.count_nonzero(p.kind != WALL)) == n_fluid  # air became flame
            assert set(p.id[flames]) <= ids
            np.testing.assert_array_equal(p.velocity[flames], [[4.0, 0.0, 0.0]] * 75)
            # the nearest air went first: every flame is nearer the centre than any air left
            centre = np.array([2.0, 1.2, 2.0])
            far = np.linalg.norm(p.position[flames] - centre, axis=1).max()
            near_air = np.linalg.norm(p.position[p.kind == AIR] - centre, axis=1).min()
            assert far <= near_air
    rest, ignited = results["ignite"]
    assert ignited <= rest + 1e-12
    _, inserted = results["insert"]
    assert inserted > 2 * rest  # the old emission lands flames deep inside the air


def test_ignition_heats_each_flame_to_the_source_temperature_in_its_time():
    sim = Simulation(_scene("ignite", count=40, ignition_time=0.05, duration=0.01,
                            settle="none"))
    first = None
    while sim.time < 0.2:
        started = sim.time
        sim.step()
        p = sim.particles
        if first is None and np.any(p.kind == FLAME):
            first = int(p.id[p.kind == FLAME][0])
            t_made = started  # made at the start of this step, heated during it
        if first is not None:
            row = np.flatnonzero(p.id == first)
            if len(row) and sim.time - t_made < 0.045:
                assert p.temperature[row[0]] < 1800.0  # still heating
    p = sim.particles
    flames = p.kind == FLAME
    assert flames.sum() == 40 and np.all(p.heat_rate[flames] == 0.0)  # done heating
    # reached 1800 K, then radiation cooled them: below the source temperature, well above air
    assert np.all(p.temperature[flames] > 1000.0) and np.all(p.temperature[flames] < 1800.0)
    # radii follow temperature (from the start of the last step: one step of cooling behind)
    np.testing.assert_allclose(p.radius[flames],
                               radius_from_temperature(p.mass[flames], p.temperature[flames],
                                                       sim.scene.model.k), rtol=5e-3)


def test_instant_ignition_sets_the_source_temperature():
    sim = Simulation(_scene("ignite", ignition_time=0.0, settle="none"))
    sim.time = 0.1
    sim.sources[0].emit(sim.particles, sim.time, sim.rng, sim.scene.model.k)
    p = sim.particles
    assert np.all(p.temperature[p.kind == FLAME] == 1800.0)


@pytest.mark.parametrize("mode", ["ignite", "insert"])
def test_exactly_count_flames_over_the_window(mode):
    sim = Simulation(_scene(mode, count=123, duration=0.15, settle="none"))
    first_id, n_air = sim.particles.next_id, sim.n_air_init
    made = []
    while sim.time < 0.25:
        sim.step()
        made.append(sim.sources[0].emitted)
    assert made[-1] == 123 and made == sorted(made)
    p = sim.particles
    if mode == "ignite":  # 123 air particles became flames
        assert p.next_id == first_id and np.count_nonzero(p.kind == FLAME) + np.count_nonzero(
            p.kind == AIR) <= n_air
        assert np.count_nonzero(p.kind == FLAME) == 123  # none has left yet
    else:  # 123 new particles (outflow only, no inflow rule: no other ids)
        assert p.next_id - first_id == 123


def test_too_little_air_to_ignite_falls_back_to_insertion():
    sim = Simulation(_scene("ignite", count=10, settle="none"))
    p = sim.particles
    p.kind[p.kind == AIR] = FLAME  # no air left anywhere
    before = p.n
    source = FlameSource(sim.scene.explosion[0])
    assert source.emit(p, 1.0, sim.rng, sim.scene.model.k) == 10
    assert p.n == before + 10


def test_a_sustained_source_emits_at_its_rate_over_its_window():
    """Flames due by each step's start are made then: floor(count (t - start) / duration)."""
    spec = _scene("ignite", count=500, duration=2.0, settle="none").explosion[0]
    source = FlameSource(spec.model_copy(update={"start": 0.5}))
    p = Simulation(_scene("ignite", count=500, settle="none")).particles
    rng = np.random.default_rng(0)
    for t in np.arange(0.0, 3.0, 0.037):
        source.emit(p, t, rng, 0.003)
        expected = int(np.floor(500 * np.clip((t - 0.5) / 2.0, 0.0, 1.0) + 1e-9))
        assert source.emitted == expected == np.count_nonzero(p.kind == FLAME)
    assert source.emitted == 500


def _jet_scene(drive):
    return validate_scene({
        "domain": {"size": [4.0, 3.0, 4.0]}, "boundary": OPEN_FLOOR,
        "air": {"settle": "none"}, "model": {"c_buo": 0.0},
        "explosion": [{"position": [2.0, 1.2, 2.0], "radius": 0.8, "count": 20,
                       "start": 0.1, "duration": 0.2, "drive": drive,
                       "velocity": [3.0, 0.0, -1.0]}]})


@pytest.mark.parametrize("drive", ["flames", "jet"])
def test_a_jet_drives_all_the_gas_of_its_ball_while_it_emits(drive):
    sim = Simulation(_jet_scene(drive))
    p = sim.particles
    rng = np.random.default_rng(0)
    centre, v = np.array([2.0, 1.2, 2.0]), np.array([3.0, 0.0, -1.0])
    fluid = p.kind != WALL
    p.pending[np.flatnonzero(fluid)[::7]] = True  # pending inflow is never driven
    for t, active in ((0.05, False), (0.2, True), (0.35, False)):
        p.velocity[:] = 0.0
        sim.sources[0].emit(p, t, rng, sim.scene.model.k)
        inside = np.linalg.norm(p.position - centre, axis=1) <= 0.8
        driven = inside & (p.kind != WALL) & ~p.pending
        moving = np.any(p.velocity != 0.0, axis=1)
        flames = p.kind == FLAME
        if drive == "jet" and active:
            assert np.count_nonzero(driven & (p.kind == AIR)) > 10  # the air too, not only flames
            np.testing.assert_array_equal(p.velocity[driven], np.tile(v, (driven.sum(), 1)))
            assert not np.any(moving & ~driven)
        else:  # only the flames made by this call move
            assert not np.any(moving & ~flames)
