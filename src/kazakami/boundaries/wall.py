"""Wall faces (§4.5): one layer of wall particles on the face (placed by `kazakami.lattice`),
and the wall support, which the integrator takes implicitly (`physics.terms.wall_support_step`,
`timestep.integrate`): it pushes a particle back the harder the closer it comes to the plane,
and no step ends on or beyond it.

**[choice, safety]** Should a fluid particle still end a step beyond a wall plane, it is put
back inside at its mirror position (`d_b -> -d_b`) with its velocity unchanged: the rule moves
particles but adds no momentum (an elastic reflection here once pumped momentum into the gas:
half the upward momentum of a blast). These events are counted as `wall_corrections` in the
log; with the wall support there are none (docs/model.md).
"""

from __future__ import annotations

import numpy as np

from ..faces import axis_of, distance_to_face, signed_distance
from .base import WALL, BoundaryRule, StepContext


class WallSafety(BoundaryRule):
    name = "wall"
    order = 0
    support = True

    def apply(self, ctx: StepContext) -> None:
        p = ctx.particles
        rows = ctx.outside[p.kind[ctx.outside] != WALL]
        for face in self.faces:
            d_b = signed_distance(p.position[rows], face, ctx.box)
            crossed = d_b < 0.0
            if not crossed.any():
                continue
            p.position[rows[crossed], axis_of(face)] = distance_to_face(-d_b[crossed], face,
                                                                        ctx.box)
            ctx.events.wall_corrections += int(np.count_nonzero(crossed))
