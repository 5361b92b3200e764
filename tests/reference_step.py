"""A plain SciPy + numpy reference of kazakami's step, for speed comparisons (no numba).

This is what a competent user would write without numba: a `scipy.spatial.cKDTree` built on
the positions every step, the candidate pairs from `query_pairs(..., output_type="ndarray")`,
then vectorised numpy over the pair arrays and `np.bincount` for the scatter. The physics is
kazakami's, term by term, re-written in numpy from the formulas of `kazakami.physics.terms`
(none of its numba functions is called):

- pair terms (`kazakami.physics.pair_pass`), for every non-pending fluid particle `i` and its
  neighbours `j` (`d < r_i + r_j`), with weight `w = 1 - d/R` (linear) or `R/d - 1` (mps):
  repulsion `c_int w (x_i - x_j)/d`; normalised viscosity `c_vis sum w (u_j - u_i) / sum w`;
  conduction `c_con w (T_j - T_i)` from fluid neighbours only; number density `sum w`;
  stiffness `sum c_int |dw/dd|`; neighbour-averaged velocity (itself with weight 1);
- the virtual neighbour of each open face (§4.5): own radius, at distance
  `2 r c_dis + max(d_b, 0)`, pushing `c_int w` along the inward normal, no drag, no heat;
- per-particle terms: buoyancy `c_buo g (T - T_a)/T_a` along +y, radiation
  `-c_rad ((T - T_a)/(T_max - T_a))^4`;
- the step (`ReferenceStep.step`): radii from temperature (`r = (3 k m T / 4π)^(1/3)`), the
  pair and particle terms, the four limits of the adaptive step, semi-implicit Euler
  (`u += a dt; x += u dt; T = max(T + Tdot dt, T_a)`, pending inflow particles coast).

Walls and pending inflow particles receive nothing but are neighbours like any other.

Not in the reference step: flame emission and the boundary rules (wall safety, outflow, the
upwind and fixed inflow). kazakami's `Simulation.step()` does those too, so a speed ratio
against this reference understates kazakami's advantage slightly (they are ~10 % of its step).

Neighbour search, the competent way for mixed radii: hot flames are up to 1.84 r_air, and one
tree queried at `2 r_max` would return ~6x as many far-away air-air candidates. So, like
kazakami's two grids, particles with `r <= r_cut` ("small") and the others ("large") get one
tree each: small-small pairs from `query_pairs(2 r_small_max)`, large-large from
`query_pairs(2 r_large_max)`, large-small from `sparse_distance_matrix`. `r_cut=None` gives the
single-tree version.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, fields

import numpy as np
from scipy.spatial import cKDTree

WALL = 2  # kazakami.particles: AIR, FLAME, WALL = 0, 1, 2
SMALL_RADIUS_FACTOR = 1.1  # as kazakami.simulation: r <= 1.1 r_air shares the small tree


@dataclass
class ReferenceParams:
    """The model constants the step needs (scene keys, see kazakami.scene.schema)."""

    c_dis: float = 0.8  # air.spacing_factor
    c_int: float = 15.0
    c_vis: float = 0.1
    c_con: float = 0.5
    weight: str = "linear"  # or "mps"
    c_buo: float = 0.5
    gravity: float = 9.8
    T_a: float = 288.0
    c_rad: float = 1000.0
    T_max: float = 1800.0  # max(explosion temperatures, 2 T_a), as Simulation.T_max
    k: float = 0.003
    r_air: float = 0.172765  # for the step limits and r_cut
    dt_max: float = 1.0 / 60.0
    cfl: float = 0.5
    c_acc: float = 0.5
    c_stiff: float = 1.0

    @classmethod
    def from_scene(cls, scene) -> ReferenceParams:
        m, a, t = scene.model, scene.air, scene.time
        r_air = (3.0 * m.k * a.mass * a.temperature / (4.0 * math.pi)) ** (1.0 / 3.0)
        T_max = max([e.temperature for e in scene.explosion] + [2.0 * a.temperature])
        return cls(c_dis=a.spacing_factor, c_int=m.c_int, c_vis=m.c_vis, c_con=m.c_con,
                   weight=m.weight, c_buo=m.c_buo, gravity=m.gravity, T_a=a.temperature,
                   c_rad=m.c_rad, T_max=T_max, k=m.k, r_air=r_air, dt_max=t.dt_max, cfl=t.cfl,
                   c_acc=t.c_acc, c_stiff=t.c_stiff)

    @classmethod
    def coerce(cls, params) -> ReferenceParams:
        if isinstance(params, cls):
            return params
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in dict(params).items() if k in names})


# ----------------------------------------------------------------------------- pairs
def candidate_pairs(positions, radius, r_cut: float | None = None) -> np.ndarray:
    """(M, 2) int64 row pairs, each unordered pair once, that may interact: every pair with
    `d < r_i + r_j` is among them. Two trees split at `r_cut`, or one when None."""
    pad = 1.0 + 1e-9  # the tree's distance rounds differently from ours: never lose a pair
    r_max = float(radius.max()) if len(radius) else 0.0
    small = radius <= r_cut if r_cut is not None else None
    if small is None or small.all() or not small.any():
        tree = cKDTree(positions, balanced_tree=False, compact_nodes=False)
        return tree.query_pairs(2.0 * r_max * pad, output_type="ndarray")
    s_rows = np.flatnonzero(small)
    l_rows = np.flatnonzero(~small)
    rs = float(radius[s_rows].max())
    rl = float(radius[l_rows].max())
    ts = cKDTree(positions[s_rows], balanced_tree=False, compact_nodes=False)
    tl = cKDTree(positions[l_rows], balanced_tree=False, compact_nodes=False)
    ss = s_rows[ts.query_pairs(2.0 * rs * pad, output_type="ndarray")]
    ll = l_rows[tl.query_pairs(2.0 * rl * pad, output_type="ndarray")]
    ls = tl.sparse_distance_matrix(ts, (rl + rs) * pad, output_type="ndarray")
    ls = np.column_stack([l_rows[ls["i"]], s_rows[ls["j"]]])
    return np.concatenate([ss.reshape(-1, 2), ll.reshape(-1, 2), ls.reshape(-1, 2)])


def _weight_and_slope(d, R, mps: bool):
    """`w` and `|dw/dd|` (terms.weight / terms.weight_slope) for pairs with `d < R`."""
    if mps:
        dd = np.maximum(d, 1e-12 * R)
        return R / dd - 1.0, R / (dd * dd)
    return 1.0 - d / R, 1.0 / R


def _scatter(i, j, ci, cj, n):
    """Per row: sum of `ci` over pairs where it is `i` plus `cj` where it is `j`."""
    return np.bincount(i, ci, n) + np.bincount(j, cj, n)


def _scatter_anti(i, j, c, n):
    """`_scatter(i, j, c, -c, n)`: a term that is opposite for the two rows of a pair."""
    return np.bincount(i, c, n) - np.bincount(j, c, n)


def reference_pair_terms(positions, velocities, temperature, radius, mass, kind, box, open_face,
                         params, *, pending=None, r_cut: float | None = -1.0,
                         pairs: np.ndarray | None = None, scales: bool = False) -> dict:
    """The pair pass of kazakami in numpy: dict(acc, tdot, density, stiffness, u_avg) over all
    rows (walls and pending rows: zeros, `u_avg = u`).

    `r_cut`: split of the two trees (default -1: `1.1 r_air`, as kazakami; None: one tree).
    `pairs`: precomputed candidate pairs (else `candidate_pairs`). With `scales=True` the dict
    also holds `acc_scale` and `tdot_scale`, per row the sum of the absolute values of the
    terms added into `acc` and `tdot`: the size that their rounding error is relative to."""
    prm = ReferenceParams.coerce(params)
    pos = np.asarray(positions, np.float64)
    vel = np.asarray(velocities, np.float64)
    temp = np.asarray(temperature, np.float64)
    radius = np.asarray(radius, np.float64)
    mass = np.asarray(mass, np.float64)
    kind = np.asarray(kind)
    n = len(pos)
    pending = np.zeros(n, bool) if pending is None else np.asarray(pending, bool)
    fluid = kind != WALL
    active = fluid & ~pending
    mps = prm.weight == "mps"
    c_int, c_vis, c_con = prm.c_int, prm.c_vis, prm.c_con
    if pairs is None:
        cut = SMALL_RADIUS_FACTOR * prm.r_air if r_cut == -1.0 else r_cut
        pairs = candidate_pairs(pos, radius, cut)
    i = pairs[:, 0]
    j = pairs[:, 1]

    # the pairs that interact and have at least one receiver
    dx = pos[i, 0] - pos[j, 0]
    dy = pos[i, 1] - pos[j, 1]
    dz = pos[i, 2] - pos[j, 2]
    d2 = dx * dx + dy * dy + dz * dz
    R = radius[i] + radius[j]
    keep = (d2 < R * R) & (active[i] | active[j])
    i, j, dx, dy, dz, d2, R = i[keep], j[keep], dx[keep], dy[keep], dz[keep], d2[keep], R[keep]
    d = np.sqrt(d2)
    w, slope = _weight_and_slope(d, R, mps)
    f = np.divide(c_int * w, d, out=np.zeros_like(d), where=d > 0.0)  # repulsion / d

    fx = _scatter_anti(i, j, f * dx, n)
    fy = _scatter_anti(i, j, f * dy, n)
    fz = _scatter_anti(i, j, f * dz, n)
    vi, vj = vel[i], vel[j]
    du = vj - vi
    wdu = w[:, None] * du  # the viscous sum of eq. 6: w (u_j - u_i), and the opposite for j
    vx = _scatter_anti(i, j, wdu[:, 0], n)
    vy = _scatter_anti(i, j, wdu[:, 1], n)
    vz = _scatter_anti(i, j, wdu[:, 2], n)
    sx = vel[:, 0] + _scatter(i, j, w * vj[:, 0], w * vi[:, 0], n)
    sy = vel[:, 1] + _scatter(i, j, w * vj[:, 1], w * vi[:, 1], n)
    sz = vel[:, 2] + _scatter(i, j, w * vj[:, 2], w * vi[:, 2], n)
    wsum = _scatter(i, j, w, w, n)
    Kp = c_int * slope
    K = _scatter(i, j, Kp, Kp, n)
    cw = c_con * w
    dT = temp[j] - temp[i]
    ci = np.where(fluid[j], cw * dT, 0.0)  # conduction from fluid neighbours only
    cj = np.where(fluid[i], cw * -dT, 0.0)
    tdot = _scatter(i, j, ci, cj, n)
    if scales:
        fa = c_int * w  # the size of the repulsion, a bound of each of its components
        f_abs = _scatter(i, j, fa, fa, n)
        wdu_abs = np.abs(wdu).sum(axis=1)
        v_abs = _scatter(i, j, wdu_abs, wdu_abs, n)
        tdot_scale = _scatter(i, j, np.abs(ci), np.abs(cj), n)

    # virtual neighbours of the open faces: they move with i (no drag) and conduct nothing
    rows = np.flatnonzero(active)
    r = radius[rows]
    ff = np.zeros((len(rows), 3))
    vw = np.zeros(len(rows))
    vK = np.zeros(len(rows))
    for face in range(6):
        if not open_face[face]:
            continue
        axis, lower = face // 2, face % 2 == 0
        d_b = pos[rows, axis] if lower else box[axis] - pos[rows, axis]
        dv = 2.0 * r * prm.c_dis + np.maximum(d_b, 0.0)
        Rv = 2.0 * r
        inside = dv < Rv
        wv = np.zeros_like(dv)
        sv = np.zeros_like(dv)
        wv[inside], sv[inside] = _weight_and_slope(dv[inside], Rv[inside], mps)
        inside &= wv > 0.0
        wv = np.where(inside, wv, 0.0)
        push = c_int * wv
        ff[:, axis] += push if lower else -push
        vw += wv
        vK += np.where(inside, c_int * sv, 0.0)
    fx[rows] += ff[:, 0]
    fy[rows] += ff[:, 1]
    fz[rows] += ff[:, 2]
    u = vel[rows]
    sx[rows] += vw * u[:, 0]
    sy[rows] += vw * u[:, 1]
    sz[rows] += vw * u[:, 2]
    wsum[rows] += vw
    K[rows] += vK

    # normalised viscosity, acceleration, and nothing for walls and pending rows
    ws = wsum[rows]
    has = ws > 0.0
    safe = np.where(has, ws, 1.0)
    inv_m = 1.0 / mass[rows]
    acc = np.zeros((n, 3))
    for a, (fa_, va) in enumerate(((fx, vx), (fy, vy), (fz, vz))):
        total = fa_[rows] + np.where(has, c_vis * va[rows] / safe, 0.0)
        acc[rows, a] = total * inv_m
    out_tdot = np.zeros(n)
    out_tdot[rows] = tdot[rows]
    density = np.zeros(n)
    density[rows] = ws
    stiffness = np.zeros(n)
    stiffness[rows] = K[rows]
    u_avg = vel.copy()
    norm = 1.0 / (1.0 + ws)
    u_avg[rows, 0] = sx[rows] * norm
    u_avg[rows, 1] = sy[rows] * norm
    u_avg[rows, 2] = sz[rows] * norm
    out = {"acc": acc, "tdot": out_tdot, "density": density, "stiffness": stiffness, "u_avg": u_avg,
               "n_pairs": len(i), "n_candidates": len(pairs)}
    if scales:
        acc_scale = np.zeros(n)
        acc_scale[rows] = (f_abs[rows] + c_int * vw
                           + np.where(has, c_vis * v_abs[rows] / safe, 0.0)) * inv_m
        out["acc_scale"] = acc_scale
        tdot_sc = np.zeros(n)
        tdot_sc[rows] = tdot_scale[rows]
        out["tdot_scale"] = tdot_sc
    return out


# ----------------------------------------------------------------------------- per particle
def reference_radii(temperature, mass, radius, kind, params) -> None:
    """`r = (3 k m T / 4π)^(1/3)` for every fluid row, in place (walls keep theirs)."""
    prm = ReferenceParams.coerce(params)
    fl = kind != WALL
    radius[fl] = (3.0 * prm.k * mass[fl] * temperature[fl] / (4.0 * math.pi)) ** (1.0 / 3.0)


def reference_particle_terms(temperature, kind, pending, acc, tdot, params) -> None:
    """Add buoyancy (+y) to `acc` and radiation to `tdot`, in place, for non-pending fluid."""
    prm = ReferenceParams.coerce(params)
    rows = np.flatnonzero((kind != WALL) & ~np.asarray(pending, bool))
    T = temperature[rows]
    acc[rows, 1] += prm.c_buo * prm.gravity * (T - prm.T_a) / prm.T_a
    theta = np.maximum(T - prm.T_a, 0.0) / (prm.T_max - prm.T_a)
    tdot[rows] += -prm.c_rad * theta**4


def reference_forces(positions, velocities, temperature, radius, mass, kind, box, open_face,
                     params, *, pending=None, scales: bool = False, **kw) -> dict:
    """Pair terms plus the per-particle terms: the `acc` and `tdot` the integrator uses."""
    n = len(positions)
    pending = np.zeros(n, bool) if pending is None else np.asarray(pending, bool)
    out = reference_pair_terms(positions, velocities, temperature, radius, mass, kind, box,
                               open_face, params, pending=pending, scales=scales, **kw)
    reference_particle_terms(np.asarray(temperature, np.float64), np.asarray(kind), pending,
                             out["acc"], out["tdot"], params)
    if scales:
        prm = ReferenceParams.coerce(params)
        rows = np.flatnonzero((np.asarray(kind) != WALL) & ~pending)
        T = np.asarray(temperature)[rows]
        out["acc_scale"][rows] += np.abs(prm.c_buo * prm.gravity * (T - prm.T_a) / prm.T_a)
        theta = np.maximum(T - prm.T_a, 0.0) / (prm.T_max - prm.T_a)
        out["tdot_scale"][rows] += prm.c_rad * theta**4
    return out


def step_limits(velocity, acc, mass, stiffness, kind, pending, params) -> tuple[float, str]:
    """The four limits of the adaptive step (kazakami.timestep): (dt, binding limit)."""
    prm = ReferenceParams.coerce(params)
    fluid = kind != WALL
    active = fluid & ~pending
    v_max = math.sqrt(float((velocity[fluid] ** 2).sum(axis=1).max(initial=0.0)))
    a_max = math.sqrt(float((acc[active] ** 2).sum(axis=1).max(initial=0.0)))
    sel = active & (stiffness > 0.0)
    mk = float((mass[sel] / stiffness[sel]).min()) if sel.any() else math.inf
    limits = {
        "dt_max": prm.dt_max,
        "speed": prm.cfl * prm.r_air / v_max if v_max > 0 else math.inf,
        "acceleration": prm.c_acc * math.sqrt(prm.r_air / a_max) if a_max > 0 else math.inf,
        "stiffness": prm.c_stiff * math.sqrt(mk) if math.isfinite(mk) else math.inf,
    }
    name = min(limits, key=limits.get)
    return limits[name], name


def wall_support(s: dict, rows, box, open_face, c_int: float, dt: float) -> None:
    """The implicit wall support of kazakami.timestep.integrate, in place: along each wall
    face's normal, a step that would end within r of the plane ends where
    `y = y0 + (c_int dt^2 / m)(r / y - 1)` instead (the root in (0, r) of the quadratic), for
    the fluid `rows` (a mask; pending inflow particles included)."""
    rows = np.flatnonzero(rows)
    for face in range(6):
        if open_face[face]:
            continue
        axis, lower = face // 2, face % 2 == 0
        plane, inward = (0.0, 1.0) if lower else (box[axis], -1.0)
        y0 = inward * (s["position"][rows, axis] - plane)
        r = s["radius"][rows]
        k = c_int * dt * dt / s["mass"][rows]
        hit = y0 < r
        b = y0[hit] - k[hit]
        y = (b + np.sqrt(b * b + 4.0 * k[hit] * r[hit])) / 2.0
        moved = rows[hit]
        s["velocity"][moved, axis] += inward * (y - y0[hit]) / dt
        s["position"][moved, axis] = plane + inward * y


# ----------------------------------------------------------------------------- the step
STATE_FIELDS = ("position", "velocity", "temperature", "mass", "radius", "kind", "pending", "id")


class ReferenceStep:
    """A particle state (its own copies of the arrays) advanced by the reference step.

    `ReferenceStep.from_particles(sim.particles, params, box, open_face)` copies the live rows
    of a kazakami `Particles`; `step()` advances one adaptive step and returns its record."""

    def __init__(self, arrays: dict, params, box, open_face, r_cut: float | None = -1.0):
        self.s = {k: np.array(arrays[k], copy=True) for k in STATE_FIELDS if k in arrays}
        self.params = ReferenceParams.coerce(params)
        self.box = np.asarray(box, np.float64)
        self.open_face = np.asarray(open_face, bool)
        self.r_cut = r_cut
        self.time = 0.0

    @classmethod
    def from_particles(cls, p, params, box, open_face, **kw) -> ReferenceStep:
        return cls({k: getattr(p, k) for k in STATE_FIELDS}, params, box, open_face, **kw)

    @property
    def n(self) -> int:
        return len(self.s["position"])

    def forces(self, scales: bool = False) -> dict:
        s = self.s
        return reference_forces(s["position"], s["velocity"], s["temperature"], s["radius"],
                                s["mass"], s["kind"], self.box, self.open_face, self.params,
                                pending=s["pending"], r_cut=self.r_cut, scales=scales)

    def step(self, dt: float | None = None) -> dict:
        """Radii, pair and particle terms, step limits, semi-implicit Euler. `dt` forces the
        step length (e.g. kazakami's); the limits are computed anyway."""
        s, prm = self.s, self.params
        t = {}
        t0 = time.perf_counter()
        reference_radii(s["temperature"], s["mass"], s["radius"], s["kind"], prm)
        t["radii"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        cut = SMALL_RADIUS_FACTOR * prm.r_air if self.r_cut == -1.0 else self.r_cut
        pairs = candidate_pairs(s["position"], s["radius"], cut)
        t["trees_and_pairs"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        out = reference_pair_terms(s["position"], s["velocity"], s["temperature"], s["radius"],
                                   s["mass"], s["kind"], self.box, self.open_face, prm,
                                   pending=s["pending"], pairs=pairs)
        t["pair_terms"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        acc, tdot = out["acc"], out["tdot"]
        reference_particle_terms(s["temperature"], s["kind"], s["pending"], acc, tdot, prm)
        t["particle_terms"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        dt_own, limit = step_limits(s["velocity"], acc, s["mass"], out["stiffness"], s["kind"],
                                    s["pending"], prm)
        if dt is None:
            dt = dt_own
        t["dt_limits"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        fluid = s["kind"] != WALL
        active = fluid & ~s["pending"]
        s["velocity"][active] += acc[active] * dt
        s["temperature"][active] = np.maximum(s["temperature"][active] + tdot[active] * dt,
                                              prm.T_a)
        s["position"][fluid] += s["velocity"][fluid] * dt
        wall_support(s, fluid, self.box, self.open_face, prm.c_int, dt)
        t["integrate"] = time.perf_counter() - t0
        self.time += dt
        return {"dt": dt, "dt_own": dt_own, "dt_limit": limit, "stages_s": t,
                "n_candidates": len(pairs), "n_pairs": out["n_pairs"], "forces": out}


# ----------------------------------------------------------------------------- agreement
def agreement(ref: dict, acc, tdot, density) -> dict:
    """Largest differences of kazakami's `acc`, `tdot`, `density` from the reference's.

    - `*_rel_global`: max |difference| / max |reference value| over all rows;
    - `*_rel_scale`: max over rows of |difference| / (sum of |terms| of that row) (needs
      `scales=True`): rounding of a sum of k terms is below k eps times that scale, so this
      is the meaningful relative error (a net force can cancel to ~0, its own size cannot be
      the denominator);
    - `acc_rel_own`: max |da| / |a| over rows with |a| above 1e-6 of their scale."""
    out = {}
    for name, got in (("acc", acc), ("tdot", tdot), ("density", density)):
        want = ref[name]
        diff = np.abs(np.asarray(got) - want)
        if diff.ndim == 2:
            diff = diff.max(axis=1)
        top = float(np.abs(want).max()) if want.size else 0.0
        out[f"{name}_max_abs"] = float(diff.max(initial=0.0))
        out[f"{name}_rel_global"] = float(diff.max(initial=0.0)) / top if top > 0 else 0.0
        scale = ref.get(f"{name}_scale") if name != "density" else np.abs(want)
        if scale is not None:
            sel = scale > 0
            out[f"{name}_rel_scale"] = float((diff[sel] / scale[sel]).max(initial=0.0))
    if "acc_scale" in ref:
        a = np.linalg.norm(ref["acc"], axis=1)
        da = np.linalg.norm(np.asarray(acc) - ref["acc"], axis=1)
        sel = a > 1e-6 * ref["acc_scale"]
        out["acc_rel_own"] = float((da[sel] / a[sel]).max(initial=0.0))
        out["acc_rel_own_rows"] = int(sel.sum())
    return out
