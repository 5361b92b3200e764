"""The settle's minimiser: FIRE over movable air among fixed particles, on neighbour lists.

FIRE, the fast inertial relaxation engine (Bitzek et al., PRL 97, 170201, 2006), in the form
of "FIRE 2.0" (Guénolé et al., Comput. Mater. Sci. 175, 109584, 2020): semi-implicit Euler
steps whose velocity is mixed toward the force, `v <- (1 - alpha) v + alpha |v| a / |a|`; the
step grows and `alpha` shrinks while the power `P = a·v` stays positive; on `P <= 0` the step
shrinks, the positions go back half a step and the system stops. All particles have one mass,
so accelerations stand for forces.

`Relaxer` holds one system: the movable particles, fixed ones (walls; the caller may add frozen
air) and ghost copies across periodic axes, which follow their sources. Outflow is active: a
movable particle with `d_b < -r` on an open face is deleted (SPEC §4 [choice, settle], §4.3).
The forces come from `kazakami.settle.kernels` (the pair pass's conservative part on neighbour
lists). The lists have a skin and are rebuilt when a particle has moved more than half of it;
a particle moves at most `max_step` per step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..neighbors import counting_sort
from ..physics.terms import WEIGHTS
from . import kernels as K


@dataclass
class FireParams:
    """FIRE's constants. Times are in units of `t_unit = sqrt(m / K)` with `K = 12 c_int / (2 r)`,
    the stiffness of an air particle with twelve contacts (0.0069 s with the paper's values);
    semi-implicit Euler is stable up to about 1.4 of it in a settled packing."""

    dt_max: float = 1.0
    dt_start: float = 0.25
    dt_min: float = 0.02
    n_delay: int = 5  # steps of positive power before the step may grow
    f_inc: float = 1.1
    f_dec: float = 0.5
    alpha_start: float = 0.1
    f_alpha: float = 0.99
    skin: float = 0.5  # neighbour-list margin, in units of r (speed only, not the result)
    max_step: float = 0.0625  # largest move of one particle in one step, in units of r


@dataclass
class RelaxResult:
    x: np.ndarray  # (n, 3) final positions of the movable particles still present
    kept: np.ndarray  # (n,) index (into the input) of each row of x
    iterations: int  # force evaluations
    max_acceleration: float  # largest |a| at x
    converged: bool
    rebuilds: int  # neighbour-list rebuilds


class Relaxer:
    """FIRE for one system (see the module docstring).

    r, mass : radius and mass of every particle; c_dis, c_int, weight : the model ("linear" or
    "mps"). box : (3,) lengths; open_face : 6 bools (x-, x+, y-, y+, z-, z+), the faces with
    open-face support and outflow; periodic : 3 bools, axes wrapped with ghost copies (their
    faces must not be open); fixed : (F, 3) particles that push but do not move.
    """

    def __init__(self, r, mass, c_dis, c_int, weight, box, open_face, periodic=(False,) * 3,
                 fixed=None, params: FireParams | None = None):
        self.r = float(r)
        self.mass = float(mass)
        self.c_dis = float(c_dis)
        self.c_int = float(c_int)
        self.wkind = WEIGHTS[weight] if isinstance(weight, str) else int(weight)
        self.box = np.asarray(box, np.float64)
        self.open_face = np.asarray(open_face, np.bool_)
        self.periodic = np.asarray(periodic, np.bool_)
        for axis in range(3):
            if self.periodic[axis] and (self.open_face[2 * axis] or self.open_face[2 * axis + 1]):
                raise ValueError(f"axis {'xyz'[axis]} is periodic and open at once")
        self.wall_face = ~self.open_face & ~np.repeat(self.periodic, 2)
        self.params = params or FireParams()
        self.skin = self.params.skin * self.r
        self.t_unit = math.sqrt(self.mass * 2.0 * self.r / (12.0 * self.c_int))
        self.rc = 2.0 * self.r + self.skin
        pad = self.rc + 0.5 * self.r
        self.origin = -np.full(3, pad)
        self.h = 0.5 * self.rc  # cells of half the list radius: a 5x5x5 stencil scans less
        self.dims = np.maximum(1, np.ceil((self.box + 2 * pad) / self.h)).astype(np.int64)
        self.n_cells = int(np.prod(self.dims))
        self.park = self.box + 1.0e6  # where deleted particles wait for the next rebuild
        self.evaluations = 0
        self.rebuilds = 0
        self._width = 32
        self._table = None
        fixed = np.empty((0, 3)) if fixed is None else np.asarray(fixed, np.float64).reshape(-1, 3)
        if self.periodic.any() and len(fixed):
            fsrc, fshift = self._ghosts(fixed)  # fixed particles push across periodic faces too
            fixed = np.concatenate([fixed, fixed[fsrc] + fshift])
        self.fixed = np.ascontiguousarray(fixed)

    # -- neighbour lists ---------------------------------------------------------------------
    def _ghosts(self, x):
        """Sources (G,) and shifts (G, 3) of the images of `x` across the periodic axes that lie
        within reach of the box (edges and corners included)."""
        reach = self.rc
        src = np.empty(0, np.int64)
        shift = np.empty((0, 3))
        base = np.arange(len(x))
        for axis in np.flatnonzero(self.periodic):
            L = self.box[axis]
            cand_pos = np.concatenate([x, x[src] + shift])
            cand_src = np.concatenate([base, src])
            cand_shift = np.concatenate([np.zeros((len(x), 3)), shift])
            new_src, new_shift = [src], [shift]
            for side, sel in (
                (1.0, cand_pos[:, axis] < reach), (-1.0, cand_pos[:, axis] >= L - reach)
            ):
                sh = cand_shift[sel].copy()
                sh[:, axis] += side * L
                new_src.append(cand_src[sel])
                new_shift.append(sh)
            src = np.concatenate(new_src)
            shift = np.concatenate(new_shift)
        return src, shift

    def _rebuild(self, x, v, ids, sort=True):
        """Wrap along the periodic axes, sort the movable rows into cell order (with `sort`),
        make the ghosts and the neighbour table. Returns (pos, v, ids, src, shift, nbr, cnt):
        rows [0, n) of `pos` are the movable particles, then the ghosts, then the fixed ones."""
        for axis in np.flatnonzero(self.periodic):
            L = self.box[axis]
            x[:, axis] %= L
            x[x[:, axis] >= L, axis] = 0.0  # -1e-17 % L == L
        n = len(x)
        if sort:
            keys = np.empty(n, np.int64)
            K.cell_keys(x, n, self.origin, self.h, self.dims, keys)
            order, _ = counting_sort(keys, self.n_cells)
            x, v, ids = x[order], v[order], ids[order]
        src, shift = self._ghosts(x)
        pos = np.concatenate([x, x[src] + shift, self.fixed])
        m = len(pos)
        keys = np.empty(m, np.int64)
        K.cell_keys(pos, m, self.origin, self.h, self.dims, keys)
        items, start = counting_sort(keys, self.n_cells)
        while True:
            if self._table is None or self._table.shape[0] < n:
                self._table = np.empty((max(n, 16), self._width), np.int32)
            nbr = self._table[:n]
            cnt = np.empty(n, np.int64)
            worst = K.neighbour_table(pos, n, self.origin, self.h, self.dims, start, items,
                                      self.rc * self.rc, nbr, cnt)
            if worst <= self._width:
                break
            self._width = int(worst * 1.25) + 4  # too narrow: widen and redo
            self._table = None
        self.rebuilds += 1
        return pos, v, ids, src, shift, nbr, cnt

    # -- evaluation ------------------------------------------------------------------------------
    def accelerations(self, x) -> np.ndarray:
        """Accelerations (n, 3) of the movable particles at `x` (n, 3), in the order of `x`."""
        x = np.array(x, np.float64).reshape(-1, 3)
        n = len(x)
        pos, v, ids, _, _, nbr, cnt = self._rebuild(x, np.zeros_like(x), np.arange(n))
        acc = np.empty((n, 3))
        sums = np.empty((n // K.BLOCK + 1, 4))
        K.accelerations(pos, n, nbr, cnt, np.ones(n, np.uint8), v, 2.0 * self.r, 1.0 / self.mass,
                        self.c_int, self.c_dis, self.wkind, self.box, self.open_face,
                        self.wall_face, acc, sums)
        out = np.empty((n, 3))
        out[ids] = acc
        return out

    # -- minimisation ------------------------------------------------------------------------------
    def relax(self, x, tol, max_iter=200_000, progress=None) -> RelaxResult:
        """FIRE from `x` (n, 3) at rest until the largest acceleration is below `tol` (or
        `max_iter` force evaluations). `progress(iterations, max_acceleration, n)` is called
        after every evaluation."""
        p = self.params
        x = np.array(x, np.float64).reshape(-1, 3)
        v = np.zeros_like(x)
        ids = np.arange(len(x))
        pos, v, ids, src, shift, nbr, cnt = self._rebuild(x, v, ids)
        n = len(ids)
        alive = np.ones(n, np.uint8)
        x_ref = pos[:n].copy()
        acc = np.empty((n, 3))
        sums = np.empty((n // K.BLOCK + 1, 4))
        stepout = np.empty_like(sums)
        R = 2.0 * self.r
        inv_m = 1.0 / self.mass
        dt = p.dt_start * self.t_unit
        dt_max = p.dt_max * self.t_unit
        dt_min = p.dt_min * self.t_unit
        alpha = p.alpha_start
        max_step = p.max_step * self.r
        half_skin2 = (0.5 * self.skin) ** 2
        n_pos = 0
        since_sort = 0
        it = 0
        amax = 0.0
        while n:
            K.accelerations(pos, n, nbr, cnt, alive, v, R, inv_m, self.c_int, self.c_dis,
                            self.wkind, self.box, self.open_face, self.wall_face, acc, sums)
            it += 1
            nb = (n + K.BLOCK - 1) // K.BLOCK
            P, vv, aa = (float(np.sum(sums[:nb, c])) for c in range(3))
            amax = math.sqrt(float(sums[:nb, 3].max()))
            if progress is not None:
                progress(it, amax, int(alive.sum()))
            if amax < tol or it >= max_iter:
                break
            restart = P <= 0.0 and it > 1
            if P > 0.0:
                n_pos += 1
                if n_pos > p.n_delay:
                    dt = min(dt * p.f_inc, dt_max)
                    alpha *= p.f_alpha
            elif restart:
                n_pos = 0
                dt = max(dt * p.f_dec, dt_min)
                alpha = p.alpha_start
                vv, P = 0.0, 0.0  # the step below starts from rest
            # |v + dt a| of the semi-implicit step, for the mixing, from the sums above
            v_new = math.sqrt(max(vv + 2.0 * dt * P + dt * dt * aa, 0.0))
            mix = alpha * v_new / math.sqrt(aa) if aa > 0.0 else 0.0
            K.fire_step(pos, v, acc, alive, n, dt, restart, 1.0 - alpha, mix, max_step, x_ref,
                        self.box, self.open_face, self.r, self.park, stepout)
            if float(stepout[:nb, 0].max()) > half_skin2:
                keep = alive.view(np.bool_)
                x, v, ids = pos[:n][keep], v[keep], ids[keep]
                since_sort += 1
                sort = since_sort >= 8  # re-sort for memory locality now and then
                if sort:
                    since_sort = 0
                pos, v, ids, src, shift, nbr, cnt = self._rebuild(x, v, ids, sort=sort)
                n = len(ids)
                alive = np.ones(n, np.uint8)
                x_ref = pos[:n].copy()
                acc = np.empty((n, 3))
            elif len(src):
                K.copy_ghosts(pos, n, src, shift)
        self.evaluations += it
        keep = alive.view(np.bool_)
        return RelaxResult(x=pos[:n][keep].copy(), kept=ids[keep].copy(), iterations=it,
                           max_acceleration=amax, converged=bool(amax < tol),
                           rebuilds=self.rebuilds)
