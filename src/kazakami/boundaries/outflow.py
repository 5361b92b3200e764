"""Outflow (§4.3): a fluid particle that leaves an outflow face by more than its radius
(`d_b < -r_i`) is deleted. Pending inflow particles are never deleted here: they are outside
the face by construction and on their way in."""

from __future__ import annotations

import numpy as np
from numba import njit

from ..faces import axis_of, distance_to_face
from .base import WALL, BoundaryRule, StepContext


@njit(cache=True)
def _leaving(position, radius, kind, pending, doomed, rows, box, face):
    axis = axis_of(face)
    out = np.zeros(len(rows), np.bool_)
    for k in range(len(rows)):
        i = rows[k]
        if kind[i] == WALL or pending[i] or doomed[i]:
            continue
        d_b = distance_to_face(position[i, axis], face, box)
        out[k] = d_b < -radius[i]
    return out


def leaving(ctx: StepContext, face: int) -> np.ndarray:
    """Rows of fluid, non-pending particles that have left `face` (`d_b < -r`)."""
    p = ctx.particles
    rows = ctx.outside  # d_b < -r implies outside the box
    return rows[_leaving(p.position, p.radius, p.kind, p.pending, ctx.doomed, rows, ctx.box, face)]


class Outflow(BoundaryRule):
    name = "outflow"
    order = 1

    def apply(self, ctx: StepContext) -> None:
        for face in self.faces:
            ctx.delete(leaving(ctx, face), face)
