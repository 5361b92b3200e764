"""Periodic faces (§4.1, §6.1 setting 2)."""

import numpy as np
import pytest
from helpers import R_AIR, context, particles, scene

from kazakami.boundaries.faces import FACE_INDEX, signed_distance
from kazakami.boundaries.periodic import Periodic
from kazakami.particles import AIR, FLAME

PERIODIC = {"y-": "wall", "y+": "outflow", "x-": "periodic", "x+": "periodic",
            "z-": "periodic", "z+": "periodic"}
XP, XM = FACE_INDEX["x+"], FACE_INDEX["x-"]


def _leaving(kind=AIR, T=288.0, n_air_init=10_000):
    s = scene(PERIODIC)
    # one particle beyond x+ by more than its radius, one still inside
    p = particles([[4.0 + 0.2, 1.3, 2.7], [2.0, 2.0, 2.0]], [[1.5, 0.2, -0.4], [0, 0, 0]],
                  kind=kind, temperature=T)
    ctx, box = context(s, p, n_air_init=n_air_init)
    box = ctx.box
    p.position[0, 0] = box[0] + 1.2 * R_AIR
    Periodic([FACE_INDEX[f] for f in ("x-", "x+", "z-", "z+")], s, None).apply(ctx)
    ctx.finish()
    return p, ctx, box


def test_leaving_x_plus_reenters_outside_x_minus():
    p, ctx, box = _leaving()
    assert p.n == 2
    new = np.flatnonzero(p.pending)
    assert len(new) == 1
    q = new[0]
    assert p.position[q, 1:] == pytest.approx([1.3, 2.7])
    assert p.velocity[q] == pytest.approx([1.5, 0.2, -0.4])
    assert signed_distance(p.position[q], XM, box) == pytest.approx(-p.radius[q])
    assert p.inflow_face[q] == XM
    assert ctx.events.inflow[XM] == 1 and ctx.events.outflow.sum() == 0


def test_flame_reenters_as_air():
    p, _, _ = _leaving(kind=FLAME, T=1500.0)
    q = np.flatnonzero(p.pending)[0]
    assert p.kind[q] == AIR and p.temperature[q] == 288.0 and p.mass[q] == 0.025
    assert p.radius[q] == pytest.approx(R_AIR, rel=1e-5)


def test_above_the_cap_it_is_deleted():
    p, ctx, _ = _leaving(n_air_init=1)
    assert p.n == 1 and not p.pending.any()
    assert ctx.events.outflow[XP] == 1
