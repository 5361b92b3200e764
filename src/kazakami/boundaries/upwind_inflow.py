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
  drifting, where "smoothed" blows them out (docs/upwind.md, docs/history/upwind.md). Its cap
  is 1.05 (a diagonal wind overfills the crystal to 1.076 under 1.1).
- `"smoothed"` (SPEC §5 [choice]): (a) the exclusion counts *any* particle (fluid, pending or
  wall), and (b) the candidate's neighbour-averaged velocity (pair pass `u_avg`) replaces `u_i`
  in the inward-speed test, the back-trace and the injected velocity, which damps the paper
  rule's ratchet in a steady wind; (c) `rho_0` is the median number density of the air at
  t = 0, (d) the exclusion radius is 0.95 `2 r c_dis` and (e) the cap is `1.1 N_air_init`
  (docs/history/upwind.md).
- `"paper"`: exactly the steps above (exclusion 1, cap 1, the lattice's `rho_0`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numba import njit, prange

from ..faces import axis_of, distance_to_face, inside_rectangle, inward, is_lower, signed_distances
from ..physics.terms import radius_from_temperature, rest_density
from ..stability import sound_speed
from .base import AIR, WALL, BoundaryRule, StartContext, StepContext
from .exclusion import accept
from .impedance import FaceImpedance


@njit(parallel=True, cache=True)
def _classify_shell(near, position, velocity, radius, density, kind, doomed, pending, faces,
                    box, c_near, rho_max, v_min, obstacle_reach, mask):
    """Bits of `mask[q]` for row `i = near[q]`: bit `b < k` (k faces), `i` meets the three
    conditions of step 1 for `faces[b]`; bit `k`, `i` is pending; bit `k + 1`, `i` is not deleted
    and lies closer than `obstacle_reach` to one of `faces` (or beyond it)."""
    k = len(faces)
    for q in prange(len(near)):
        i = near[q]
        live = kind[i] != WALL and not doomed[i] and not pending[i]
        candidate = live and density[i] < rho_max
        bits = (1 << k) if pending[i] else 0
        for b in range(k):
            axis = axis_of(faces[b])
            d_b = distance_to_face(position[i, axis], faces[b], box)
            u_n = inward(faces[b]) * velocity[i, axis]
            if candidate and abs(d_b) < c_near * radius[i] and u_n > v_min:
                bits |= 1 << b
            if not doomed[i] and d_b < obstacle_reach:
                bits |= 1 << (k + 1)
        mask[q] = bits


@njit(cache=True)
def _group_by_bit(mask, near, n_bits):
    """`near`'s rows grouped by the bits of `mask` (a row in every group whose bit it has), in
    bit order, ascending within a group: `(rows, start)`, group `b` being
    `rows[start[b]:start[b + 1]]`."""
    start = np.zeros(n_bits + 1, np.int64)
    for q in range(len(mask)):
        if mask[q] == 0:  # most of the shell
            continue
        for b in range(n_bits):
            if (mask[q] >> b) & 1:
                start[b + 1] += 1
    for b in range(n_bits):
        start[b + 1] += start[b]
    fill = start[:-1].copy()
    rows = np.empty(start[-1], np.int64)
    for q in range(len(mask)):
        if mask[q] == 0:
            continue
        for b in range(n_bits):
            if (mask[q] >> b) & 1:
                rows[fill[b]] = near[q]
                fill[b] += 1
    return rows, start


@dataclass
class Shell:
    """What the rule needs from the shell of rows near the faces, from one pass over it.

    `rows`, `face`, `d_b`, `u_n`: the candidates of step 1, face by face in the rule's face
    order, rows ascending within a face (a row near an edge can be a candidate of two faces).
    `pending`: the pending rows (the paper's obstacles, §5.3). `close`: the rows not deleted that
    lie within the obstacle reach of a face (every particle that can be within the exclusion
    radius of a traced point, for the smoothed rule's obstacles)."""

    rows: np.ndarray
    face: np.ndarray
    d_b: np.ndarray
    u_n: np.ndarray
    pending: np.ndarray
    close: np.ndarray


def scan_shell(near, position, velocity, radius, density, kind, doomed, pending, faces, box,
               c_near, c_dens, rho_0, v_min, obstacle_reach) -> Shell:
    """Step 1 and the obstacles over the rows `near` of the full arrays, without copying the
    shell: one parallel pass, then one serial pass that groups the rows. Pending, deleted
    (`doomed`) and wall rows are never candidates."""
    faces = np.asarray(faces, np.int64)
    near = np.asarray(near, np.int64)
    box = np.asarray(box, np.float64)
    k = len(faces)
    mask = np.empty(len(near), np.int64)
    _classify_shell(near, position, velocity, radius, density, kind, doomed, pending, faces, box,
                    float(c_near), float(c_dens * rho_0), float(v_min), float(obstacle_reach),
                    mask)
    grouped, start = _group_by_bit(mask, near, k + 2)
    rows = grouped[: start[k]]
    face = np.repeat(faces, np.diff(start[: k + 1]))
    d_b = signed_distances(position[rows], face, box)
    u = velocity[rows, axis_of(face)]
    u_n = np.where(is_lower(face), u, -u)
    return Shell(rows, face, d_b, u_n, grouped[start[k]: start[k + 1]],
                 grouped[start[k + 1]: start[k + 2]])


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
        self.smoothed = self.cfg.variant != "paper"  # "farfield" is "smoothed" plus impedance
        self.rho_0 = rest_density(scene.air.spacing_factor, scene.model.weight)
        self.rho_initial = None  # the smoothed variants' rho_0, measured at t = 0 (`start`)
        # candidates within c_near r; obstacles around traces up to ~2 r outside
        self.reach_factor = self.cfg.c_near + 3.0

    # -- t = 0 and checkpoints: the smoothed variants' rho_0 ---------------------------------
    def needs_initial_pass(self, particles) -> bool:
        return self.smoothed and particles.count(AIR) > 0

    def start(self, ctx: StartContext) -> None:
        """The median number density of the air at t = 0, the smoothed variants' `rho_0`."""
        if ctx.pair is not None and self.needs_initial_pass(ctx.particles):
            p = ctx.particles
            self.rho_initial = float(np.median(ctx.pair.density[: p.n][p.kind == AIR]))

    def state(self) -> dict:
        return {"rho_initial": self.rho_initial}

    def restore(self, meta: dict) -> None:
        self.rho_initial = meta.get("rho_initial")

    # -- before the integration: the face impedance of "farfield" ----------------------------
    @cached_property
    def impedance(self) -> FaceImpedance | None:
        """The outside air's answer on the rule's faces (`boundaries.impedance`), for a factor
        `[boundary.upwind] impedance` > 0 ("farfield"); None for the others."""
        factor = self.cfg.impedance_factor
        if factor <= 0:
            return None
        s, lat = self.scene, self.lattice
        c = factor * sound_speed(lat.spacing, s.model.c_int, lat.r_air, s.air.mass)
        return FaceImpedance(self.faces, np.array(lat.size, np.float64), lat.spacing, c,
                             s.air.velocity, s.model.c_buo > 0, s.air.temperature,
                             s.air.temperature if self.cfg.hot_exit_mode == "any" else np.inf,
                             self.cfg.v_min)

    def before_integrate(self, particles, dt: float) -> None:
        if self.impedance is not None:
            self.impedance.damp(particles, dt)

    # -- the boundary stage: steps 1-6 --------------------------------------------------------
    def apply(self, ctx: StepContext) -> None:
        room = ctx.room(self.cfg.cap_factor)
        if room <= 0:
            return
        p, cfg = ctx.particles, self.cfg
        smoothed = self.smoothed
        rho_0 = self.rho_initial if smoothed and self.rho_initial else self.rho_0
        vel = ctx.pair.u_avg if smoothed else p.velocity
        c_dis = self.scene.air.spacing_factor
        # A traced point lies at d_b <= -r_new of its face, so only particles closer than the
        # largest exclusion radius to one of the faces can be within it of one.
        obstacle_reach = 2.0 * ctx.r_max * c_dis * cfg.exclusion_factor
        shell = scan_shell(ctx.near, p.position, vel, p.radius, ctx.pair.density, p.kind,
                           ctx.doomed, p.pending, self.faces, ctx.box, cfg.c_near, cfg.c_dens,
                           rho_0, cfg.v_min, obstacle_reach)
        if len(shell.rows) == 0:
            return
        u = vel[shell.rows]
        order = np.argsort(-np.linalg.norm(u, axis=1), kind="stable")  # fastest first
        rows, faces, d_b, u_n, u = (a[order] for a in (shell.rows, shell.face, shell.d_b,
                                                       shell.u_n, u))
        T = p.temperature[rows]
        r_src = p.radius[rows]
        r_new = radius_from_temperature(ctx.air_mass, T, self.scene.model.k)
        traced = back_trace(p.position[rows], u, d_b, u_n, r_src, r_new, c_dis)
        inside = np.zeros(len(rows), bool)
        for face in self.faces:
            sel = faces == face
            inside[sel] = inside_rectangle(traced[sel], face, ctx.box)
        rows, faces, u, T, r_new, r_src, traced = (
            a[inside] for a in (rows, faces, u, T, r_new, r_src, traced))
        added = np.arange(ctx.n_start, p.n)  # pending rows made earlier this step
        # smoothed: any particle (fluid, pending or wall); paper: pending ones only (§5.3)
        obstacles = np.concatenate([shell.close if smoothed else shell.pending, added])
        exclusion = 2.0 * r_src * c_dis * cfg.exclusion_factor
        ok = accept(traced, exclusion, rows, p.position[obstacles], obstacles, room)
        for face in self.faces:
            sel = ok & (faces == face)
            if sel.any():
                new = ctx.add_inflow(face, traced[sel], u[sel], temperature=T[sel])
                p.radius[new] = r_new[sel]
