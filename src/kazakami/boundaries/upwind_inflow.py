"""Upwind inflow (§5), the paper's contribution: inflow placed by tracing particles back upwind.

Derivation. Air that flows in through an open face came from outside, from upwind: a particle
just inside the face that moves inward stands for the stream behind it. So every step:

1. **Candidates**: non-pending fluid particles near the face (`|d_b| < c_near r_i`), where the
   gas is thinning (`rho_i < c_dens rho_0`, so inflow fills holes and does not pile up), moving
   inward faster than `v_min` (`u_n > v_min`).
2. **Order**: all candidates of all faces, fastest first (`|u_i|`).
3. **Back-trace**: `p = x_i - (u_i / |u_i|) s`, with `s = (d_b,i + r_new) |u_i| / u_n` so that
   the new particle touches the face from outside (`d_b(p) = -r_new`); at least
   `s = 2 r_i c_dis`. A `p` outside the face's rectangle is rejected **[choice]**.
4. **Exclusion** (§5.3): `p` is rejected when a pending inflow particle (older, or made earlier
   this step) lies within `2 r_i c_dis` (times `[boundary.upwind] exclusion`: 1 for "paper").
5. **Cap** (§5.3): stop once `N_fluid + N_pending` would exceed `N_air_init` (`cap` times it).
6. The new particle is pending inflow air with `u = u_i`, `T = T_i`, `m = m_air`.

Variants (`[boundary.upwind] variant`):
- `"farfield"` (default, issue 13): `"smoothed"` plus the face impedance of
  `boundaries.impedance` (the open faces answer a flow through them as the outside air would).
  Against a far-boundary reference it keeps a lateral explosion's flames and stops the box
  drifting, where "smoothed" blows them out (docs/upwind.md).
- `"smoothed"` (SPEC §5 [choice]): (a) the exclusion counts *any* particle (fluid, pending or
  wall), and (b) the candidate's neighbour-averaged velocity (pair pass `u_avg`) replaces `u_i`
  in the inward-speed test, the back-trace and the injected velocity, which damps the paper
  rule's ratchet in a steady wind; (c) `rho_0` is the median number density of the air at
  t = 0, (d) the exclusion radius is 0.95 `2 r c_dis` and (e) the cap is `1.1 N_air_init`
  (docs/upwind.md, history).
- `"paper"`: exactly the steps above (exclusion 1, cap 1, the lattice's `rho_0`).
"""

from __future__ import annotations

import numpy as np

from ..physics.terms import radius_from_temperature, rest_density
from .base import WALL, BoundaryRule, StepContext
from .exclusion import accept
from .faces import inside_rectangle, signed_distance


def upwind_candidates(position, velocity, radius, density, eligible, face, box,
                      c_near, c_dens, rho_0, v_min):
    """Rows meeting all three candidate conditions of step 1 for `face`, and their `u_n`."""
    axis = face // 2
    sign = 1.0 if face % 2 == 0 else -1.0
    d_b = signed_distance(position, face, box)
    u_n = sign * velocity[:, axis]
    ok = eligible & (np.abs(d_b) < c_near * radius) & (density < c_dens * rho_0) & (u_n > v_min)
    rows = np.flatnonzero(ok)
    return rows, d_b[rows], u_n[rows]


def back_trace(x, u, d_b, u_n, r_source, r_new, c_dis):
    """Step 3: the traced position `p = x - u/|u| s`, `s = max((d_b + r_new)|u|/u_n, 2 r c_dis)`.

    Arrays: x, u (m,3); d_b, u_n, r_source, r_new (m,)."""
    speed = np.linalg.norm(u, axis=1)
    s = np.maximum((d_b + r_new) * speed / u_n, 2.0 * r_source * c_dis)
    return x - u / speed[:, None] * s[:, None]


class UpwindInflow(BoundaryRule):
    name = "upwind"
    order = 3

    def __init__(self, faces, scene, lattice):
        super().__init__(faces, scene, lattice)
        self.cfg = scene.boundary.upwind
        self.rho_0 = rest_density(scene.air.spacing_factor, scene.model.weight)
        # candidates within c_near r; obstacles around traces up to ~2 r outside
        self.reach_factor = self.cfg.c_near + 3.0
        self.impedance = self.cfg.impedance_factor

    def apply(self, ctx: StepContext) -> None:
        room = ctx.room(self.cfg.cap_factor)
        if room <= 0:
            return
        p, cfg = ctx.particles, self.cfg
        near = ctx.near  # candidates lie within c_near r of a face
        smoothed = cfg.variant != "paper"  # "farfield" is "smoothed" plus the face impedance
        rho_0 = ctx.rho_initial if smoothed and ctx.rho_initial else self.rho_0
        vel = (ctx.pair.u_avg if smoothed else p.velocity)[near]
        eligible = (p.kind[near] != WALL) & ~ctx.doomed[near] & ~p.pending[near]
        pos, radius, density = p.position[near], p.radius[near], ctx.pair.density[near]
        found = [upwind_candidates(pos, vel, radius, density, eligible, face, ctx.box,
                                   cfg.c_near, cfg.c_dens, rho_0, cfg.v_min)
                 for face in self.faces]
        local = np.concatenate([f[0] for f in found])  # rows of `near`
        if len(local) == 0:
            return
        faces = np.concatenate([np.full(len(f[0]), face) for f, face in zip(found, self.faces)])
        d_b = np.concatenate([f[1] for f in found])
        u_n = np.concatenate([f[2] for f in found])
        u = vel[local]
        order = np.argsort(-np.linalg.norm(u, axis=1), kind="stable")  # fastest first
        local, faces, d_b, u_n, u = local[order], faces[order], d_b[order], u_n[order], u[order]
        rows = near[local]
        T = p.temperature[rows]
        r_src = radius[local]
        r_new = radius_from_temperature(ctx.air_mass, T, self.scene.model.k)
        c_dis = self.scene.air.spacing_factor
        traced = back_trace(pos[local], u, d_b, u_n, r_src, r_new, c_dis)
        inside = np.zeros(len(rows), bool)
        for face in self.faces:
            sel = faces == face
            inside[sel] = inside_rectangle(traced[sel], face, ctx.box)
        rows, faces, u, T, r_new, r_src, traced = (
            a[inside] for a in (rows, faces, u, T, r_new, r_src, traced))
        added = np.arange(ctx.n_start, p.n)  # pending rows made earlier this step
        if smoothed:  # any particle: fluid, pending or wall
            obstacles = np.concatenate([near[~ctx.doomed[near]], added])
        else:  # pending inflow particles only (§5.3)
            obstacles = np.concatenate([near[p.pending[near]], added])
        exclusion = 2.0 * r_src * c_dis * cfg.exclusion_factor
        ok = accept(traced, exclusion, rows, p.position[obstacles], obstacles, room)
        for face in self.faces:
            sel = ok & (faces == face)
            if sel.any():
                new = ctx.add_inflow(face, traced[sel], u[sel], temperature=T[sel])
                p.radius[new] = r_new[sel]
