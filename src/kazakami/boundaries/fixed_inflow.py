"""Fixed inflow (§6.1, setting 1).

On each outflow event, while `N_fluid + N_pending < N_air_init`, one air particle (`T_a`,
`m_air`) is injected at a uniformly random position on a randomly chosen inflow face, just
outside it (`d_b = -r`), moving at `[boundary.inflow] speed` along the inward normal.
**[choice]** Up to `tries` positions are tried to keep `2 r c_dis` from every particle near
the face; when none is clear it is injected anyway at the try with the most room (skipping lost
17–21% of the air in a prototype; the paper's random position, or a try clear of pending
particles only, lands on fluid particles and sets the step's acceleration limit:
docs/model.md).
"""

from __future__ import annotations

import numpy as np

from ..faces import inward_normal, place_at_distance
from .base import BoundaryRule, StepContext
from .exclusion import clearest_try


class FixedInflow(BoundaryRule):
    name = "fixed"
    order = 2

    def apply(self, ctx: StepContext) -> None:
        wanted = min(int(ctx.events.outflow.sum()), ctx.room())
        if wanted <= 0:
            return
        p = ctx.particles
        r = ctx.r_air
        cfg = self.scene.boundary.inflow
        faces = np.asarray(self.faces)[ctx.rng.integers(len(self.faces), size=wanted)]
        tries = ctx.rng.random((wanted, cfg.tries, 3)) * ctx.box
        for face in np.unique(faces):
            block = tries[faces == face]  # a copy: place it, then write it back
            place_at_distance(block, int(face), ctx.box, -r)
            tries[faces == face] = block
        # every particle near the faces is an obstacle: pending ones feel nothing, so one
        # placed on top of a fluid particle pushes it with the full overlap force
        near = np.union1d(ctx.near, np.flatnonzero(p.pending[: p.n]))
        near = near[~ctx.doomed[near]]  # those leaving this step are gone
        chosen = clearest_try(tries, 2.0 * r * self.scene.air.spacing_factor,
                              np.ascontiguousarray(p.position[near]))
        for face in np.unique(faces):
            ctx.add_inflow(int(face), chosen[faces == face], cfg.speed * inward_normal(int(face)))
