"""Fixed inflow (§6.1 setting 1)."""

import numpy as np
import pytest
from helpers import R_AIR, context, particles, scene

from kazakami.boundaries.faces import FACE_INDEX, inward_normal, signed_distance
from kazakami.boundaries.fixed_inflow import FixedInflow
from kazakami.boundaries.outflow import Outflow

INFLOW = {"y-": "wall", "y+": "outflow",
          **{f: {"type": "outflow", "inflow": "fixed"} for f in ("x-", "x+", "z-", "z+")}}
SIDES = [FACE_INDEX[f] for f in ("x-", "x+", "z-", "z+")]


def _run(n_leaving, n_air_init, inside=5):
    s = scene(INFLOW)
    pos = [[2.0, 4.0 + 0.3, 0.4 * k + 0.2] for k in range(n_leaving)]
    pos += [[2.0, 2.0, 0.5 * k + 0.3] for k in range(inside)]
    p = particles(pos, np.zeros((len(pos), 3)))
    ctx, box = context(s, p, n_air_init=n_air_init, seed=3)
    Outflow([0, 1, 3, 4, 5], s, None).apply(ctx)
    FixedInflow(SIDES, s, None).apply(ctx)
    ctx.finish()
    return p, ctx, box


def test_one_injection_per_outflow_event():
    p, ctx, box = _run(n_leaving=4, n_air_init=1000)
    assert ctx.events.outflow[FACE_INDEX["y+"]] == 4
    new = np.flatnonzero(p.pending)
    assert len(new) == 4 == ctx.events.inflow.sum()
    for q in new:
        face = int(p.inflow_face[q])
        assert face in SIDES
        assert p.velocity[q] == pytest.approx(1.0 * inward_normal(face))
        assert signed_distance(p.position[q], face, box) == pytest.approx(-R_AIR)


def test_no_injection_at_the_cap():
    p, ctx, _ = _run(n_leaving=4, n_air_init=7)  # 9 fluid, 4 leave: room for 2
    assert p.pending.sum() == 2 and ctx.n_fluid == 7


def test_injection_keeps_off_the_fluid_at_the_face():
    """Pending particles feel nothing, so one injected onto a fluid particle pushes it with the
    whole overlap force, which then sets the step's acceleration limit. With air on every
    lattice position of the x- face, the roomiest of 10 tries lies in a gap: no new particle is
    within sqrt(r^2 + (r/2)^2) of the face's air (a random position is, about one time in four;
    all ten tries are, about once in a million)."""
    s = scene(INFLOW)
    spacing = 2 * R_AIR * s.air.spacing_factor
    grid = np.arange(0.5 * spacing, 4.0, spacing)
    face_air = np.array([[0.0, y, z] for y in grid for z in grid])
    leaving = [[2.0, 4.0 + 0.3, 0.05 * k + 0.2] for k in range(60)]
    p = particles(np.concatenate([face_air, leaving]), np.zeros((len(face_air) + 60, 3)))
    ctx, _ = context(s, p, n_air_init=10_000, seed=5)
    Outflow([0, 1, 3, 4, 5], s, None).apply(ctx)
    FixedInflow([FACE_INDEX["x-"]], s, None).apply(ctx)
    ctx.finish()
    close = np.hypot(R_AIR, 0.5 * R_AIR)

    def nearest(points):
        return np.linalg.norm(points[:, None, :] - face_air[None], axis=2).min(axis=1)

    new = p.position[p.pending]
    assert len(new) == 60
    assert nearest(new).min() >= close
    # the bound can fail: random positions on the face do come that close
    random = np.c_[np.full(60, -R_AIR), np.random.default_rng(0).random((60, 2)) * 4.0]
    assert np.mean(nearest(random) < close) > 0.1
