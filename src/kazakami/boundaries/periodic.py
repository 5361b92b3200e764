"""Periodic faces (§4.1, §6.1 setting 2), in pairs.

A particle that leaves a periodic face (`d_b < -r`) re-enters as an inflow particle outside the
opposite face (touching it), with the same tangential coordinates and velocity. A flame
re-enters as air (`T_a`, `m_air`) **[choice: T reset]**; air keeps its temperature. If
`N_fluid + N_pending` exceeds `N_air_init` at that moment, the particle is deleted instead
(counted as an outflow event of the face it left).
"""

from __future__ import annotations

from ..faces import opposite, place_at_distance
from ..physics.terms import radius_from_temperature
from .base import FLAME, BoundaryRule, StepContext
from .outflow import leaving


class Periodic(BoundaryRule):
    name = "periodic"
    order = 1

    def apply(self, ctx: StepContext) -> None:
        p = ctx.particles
        k = self.scene.model.k
        for face in self.faces:
            for row in leaving(ctx, face):
                if ctx.n_fluid > ctx.n_air_init:
                    ctx.delete([row], face)
                    continue
                T = ctx.T_a if p.kind[row] == FLAME else float(p.temperature[row])
                r_new = float(radius_from_temperature(ctx.air_mass, T, k))
                pos = p.position[row].copy()
                vel = p.velocity[row].copy()
                entry = opposite(face)
                place_at_distance(pos, entry, ctx.box, -r_new)
                ctx.delete([row], face, count_outflow=False)
                rows = ctx.add_inflow(entry, pos, vel, temperature=T)
                p.radius[rows] = r_new
