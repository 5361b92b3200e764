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
