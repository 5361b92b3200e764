"""Walls that hold and add nothing: the implicit wall support, the safety rule."""

import numpy as np
import pytest

from kazakami.boundaries import StepContext
from kazakami.boundaries.wall import WallSafety
from kazakami.particles import AIR, FLAME, WALL, Particles
from kazakami.physics.pair_pass import PairResult
from kazakami.physics.terms import wall_push, wall_support_step
from kazakami.scene import validate_scene
from kazakami.simulation import Simulation

FACES = ("x-", "x+", "y-", "y+", "z-", "z+")
OPEN_FLOOR = {"y-": "wall", **dict.fromkeys(["x-", "x+", "y+", "z-", "z+"], "outflow")}
CLOSED = dict.fromkeys(FACES, "wall")


def test_wall_support_step_is_backward_euler_on_the_mirror_push():
    r, c_int, m = 0.2, 15.0, 0.025
    for dt in (1e-3, 5e-3, 2e-2):
        k = c_int * dt * dt / m
        for y0 in (-1.0, -0.01, 0.0, 0.05, 0.19):
            y = wall_support_step(y0, r, k)
            assert 0.0 < y < r
            # the end solves y = y0 + dt^2 / m * push(y): the push at the end of the step
            assert y == pytest.approx(y0 + dt * dt / m * wall_push(y, r, c_int), rel=1e-12)
        assert wall_support_step(0.25, r, k) == 0.25  # beyond r: untouched
    # a particle pressed with any finite force rests where the push balances it, whatever dt
    for force in (5.0, 500.0, 5e5):
        y = 0.1
        for _ in range(200):
            y = wall_support_step(y - 1e-2**2 * force / m, r, c_int * 1e-2**2 / m)
        assert wall_push(y, r, c_int) == pytest.approx(force, rel=1e-9)


def test_closed_box_at_rest_stays_at_rest():
    """A settled atmosphere in a box of six walls: the wall support acts on nothing at rest."""
    sim = Simulation(validate_scene({"domain": {"size": [3.0, 3.0, 3.0]}, "boundary": CLOSED}))
    speeds, corrections = [], 0
    while sim.time < 1.0:
        rec = sim.step()
        speeds.append(rec.v_max)
        corrections += rec.events.wall_corrections
    assert corrections == 0
    assert max(speeds) < 0.05


def test_a_jet_of_flames_at_speed_40_does_not_cross_the_floor():
    scene = validate_scene({
        "domain": {"size": [3.0, 3.0, 3.0]}, "boundary": OPEN_FLOOR,
        "air": {"settle": "none"}, "model": {"c_buo": 0.0},
        "explosion": [{"position": [1.5, 1.0, 1.5], "radius": 0.4, "count": 150,
                       "duration": 0.05, "ignition_time": 0.0, "velocity": [0.0, -40.0, 0.0]}]})
    sim = Simulation(scene)
    corrections, lowest, fastest_down = 0, np.inf, 0.0
    while sim.time < 0.25:
        rec = sim.step()
        corrections += rec.events.wall_corrections
        p = sim.particles
        fluid = p.kind != WALL
        lowest = min(lowest, float(p.position[fluid, 1].min()))
        fastest_down = max(fastest_down, float(-p.velocity[fluid, 1].min()))
    assert fastest_down >= 40.0  # the jet was thrown
    assert corrections == 0 and lowest > 0.0


def test_safety_moves_a_crossed_particle_back_and_adds_no_momentum():
    box = np.array([4.0, 3.0, 4.0])
    p = Particles(capacity=8)
    p.add([[2.0, -0.05, 2.0], [2.0, 0.5, 2.0], [1.0, 0.0, 1.0]],
          velocity=[[1.0, -3.0, 0.5], [0.0, -1.0, 0.0], [0, 0, 0]],
          kind=np.array([FLAME, AIR, WALL], np.uint8), radius=0.2)
    scene = validate_scene({"domain": {"size": list(box)}, "boundary": OPEN_FLOOR})
    ctx = StepContext(p, PairResult(p.n), box, np.random.default_rng(0), 2, 0.17, 0.025, 288.0,
                      0.0, 0.01)
    velocity = p.velocity.copy()
    WallSafety([2], scene, None).apply(ctx)
    assert ctx.events.wall_corrections == 1
    np.testing.assert_allclose(p.position[0], [2.0, 0.05, 2.0])  # mirrored back inside
    np.testing.assert_array_equal(p.velocity, velocity)  # no velocity changed
    np.testing.assert_array_equal(p.position[1:], [[2.0, 0.5, 2.0], [1.0, 0.0, 1.0]])
