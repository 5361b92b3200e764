"""Fixed inflow (§6.1, setting 1).

On each outflow event, while `N_fluid + N_pending < N_air_init`, one air particle (`T_a`,
`m_air`) is injected at a uniformly random position on a randomly chosen inflow face, just
outside it (`d_b = -r`), moving at `[boundary.inflow] speed` along the inward normal.
**[choice]** Up to `tries` positions are tried to keep `2 r c_dis` from pending inflow
particles; then it is injected at the last one anyway (skipping lost 17–21% of the air in a
prototype).
"""

from __future__ import annotations

import numpy as np

from .base import BoundaryRule, StepContext
from .exclusion import accept
from .faces import inward_normal, place_at_distance


class FixedInflow(BoundaryRule):
    name = "fixed"
    order = 2

    def apply(self, ctx: StepContext) -> None:
        events = int(ctx.events.outflow.sum())
        wanted = min(events, ctx.room())
        if wanted <= 0:
            return
        p = ctx.particles
        r = ctx.r_air
        sep = 2.0 * r * self.scene.air.spacing_factor
        cfg = self.scene.boundary.inflow
        pending = [p.position[p.pending]]
        for _ in range(wanted):
            face = self.faces[int(ctx.rng.integers(len(self.faces)))]
            obstacles = np.concatenate(pending)
            tries = ctx.rng.random((cfg.tries, 3)) * ctx.box
            place_at_distance(tries, face, ctx.box, -r)
            ok = accept(tries, np.full(cfg.tries, sep), np.full(cfg.tries, -1), obstacles,
                        np.arange(len(obstacles)), 1)
            chosen = tries[np.argmax(ok)] if ok.any() else tries[-1]
            ctx.add_inflow(face, chosen, cfg.speed * inward_normal(face))
            pending.append(chosen[None, :])
