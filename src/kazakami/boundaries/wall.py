"""Wall faces (§4.5): one layer of wall particles on the face (placed by `kazakami.lattice`).

**[choice, safety]** A fluid particle that still crosses a wall plane is put back on it and its
normal velocity reflected; these events are counted as `wall_corrections` in the log.
"""

from __future__ import annotations

import numpy as np

from .base import WALL, BoundaryRule, StepContext
from .faces import signed_distance


class WallSafety(BoundaryRule):
    name = "wall"
    order = 0

    def apply(self, ctx: StepContext) -> None:
        p = ctx.particles
        rows = ctx.outside[p.kind[ctx.outside] != WALL]
        for face in self.faces:
            axis = face // 2
            crossed = rows[signed_distance(p.position[rows], face, ctx.box) < 0.0]
            if len(crossed) == 0:
                continue
            p.position[crossed, axis] = 0.0 if face % 2 == 0 else ctx.box[axis]
            v = p.velocity[crossed, axis]
            outward = v < 0.0 if face % 2 == 0 else v > 0.0
            new = np.where(outward, -v, v)
            p.velocity[crossed, axis] = new
            inward = 1.0 if face % 2 == 0 else -1.0
            ctx.events.wall_impulse += inward * float(np.sum(p.mass[crossed] * (new - v)))
            ctx.events.wall_corrections += len(crossed)
