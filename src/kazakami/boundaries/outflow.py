"""Outflow (§4.3): a fluid particle that leaves an outflow face by more than its radius
(`d_b < -r_i`) is deleted. Pending inflow particles are never deleted here: they are outside
the face by construction and on their way in."""

from __future__ import annotations

import numpy as np

from .base import WALL, BoundaryRule, StepContext
from .faces import signed_distance


def leaving(ctx: StepContext, face: int) -> np.ndarray:
    """Rows of fluid, non-pending particles that have left `face` (`d_b < -r`)."""
    p = ctx.particles
    rows = ctx.near
    gone = (p.kind[rows] != WALL) & ~ctx.doomed[rows] & ~p.pending[rows]
    gone &= signed_distance(p.position[rows], face, ctx.box) < -p.radius[rows]
    return rows[gone]


class Outflow(BoundaryRule):
    name = "outflow"
    order = 1

    def apply(self, ctx: StepContext) -> None:
        for face in self.faces:
            ctx.delete(leaving(ctx, face), face)
