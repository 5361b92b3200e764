"""The atmosphere settle (SPEC §4 [choice, settle]): a quiet packing of the air before t = 0.

The §4 lattice is no minimum of the model's energy (its planes slide; a 1e-9 perturbation melts
it within about 0.7 s). So `settle_atmosphere` displaces the start packing (`air.packing`,
`settle.packing`) by a seeded `air.perturbation` and minimises the energy of the air among the
fixed walls with FIRE (`settle.engine`) until its largest acceleration is below
`air.settle_tolerance`: the pair pass's conservative part (`c_vis = c_con = 0`, all air at
`T_a` and `r_air`), outflow on every open face (`d_b < -r`; periodic faces count as open), no
inflow. The pair pass itself has the last word on the final acceleration. Results are cached by
their inputs (`settle.cache`). What was tried to make it faster: `docs/model.md`, "The settle:
what was tried".
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..faces import FACE_NAMES
from ..lattice import Lattice, lattice_for
from ..neighbors import bin_particles
from ..particles import AIR, WALL, Particles
from ..physics.pair_pass import pair_pass
from ..physics.terms import WEIGHTS
from ..progress import progress_bar
from . import cache as _cache
from .engine import FireParams, Relaxer
from .packing import start_positions

if TYPE_CHECKING:  # the scene is read, never built, here
    from ..scene.schema import Scene

#: Bump when the algorithm changes what it returns for the same inputs (invalidates caches).
ALGORITHM_VERSION = 2  # 2: the wall support acts in the settle
#: Separates the settle's random stream from the other uses of the scene seed.
SEED_STREAM = 0x5E771E

default_cache_dir = _cache.default_cache_dir


@dataclass
class SettleResult:
    """A settled atmosphere for one domain."""

    air_position: np.ndarray  # (N, 3) float64, settled air (in start order of the survivors)
    wall_position: np.ndarray  # (W, 3) float64, the wall particles (unchanged lattice layer)
    iterations: int  # force evaluations of the minimiser (0 for settle = "none")
    removed: int  # lattice air count minus settled count (the crystal is less dense; some
    #               air may leave through open faces)
    max_acceleration: float  # final largest |a| of the air, from the pair pass
    seconds: float  # wall time of this call (a cache hit only loads)
    cached: bool  # loaded from the cache
    lattice_air: int = 0  # air count of the §4 placement before the settle
    cache_path: str | None = None  # the cache file used or written, if any

    @property
    def n_air(self) -> int:
        return len(self.air_position)


def open_faces(lattice: Lattice) -> np.ndarray:
    """6 bools in `FACE_NAMES` order: every face that is not a wall (periodic ones included)."""
    return np.array([f not in lattice.walls for f in FACE_NAMES], np.bool_)


def pair_pass_accelerations(air, walls, r, mass, temperature, box, open_face, c_dis, c_int,
                            weight, periodic=(False,) * 3) -> np.ndarray:
    """Accelerations (N, 3) of `air` among `walls` from the pair pass with `c_vis = c_con = 0`
    plus the wall support of every face neither open nor `periodic` (which the time step takes
    in `integrate`): the independent check of the minimiser's kernel, in the order of `air`."""
    air = np.asarray(air, np.float64).reshape(-1, 3)
    walls = np.asarray(walls, np.float64).reshape(-1, 3)
    p = Particles(capacity=len(air) + len(walls) + 1)
    p.add(air, radius=r, mass=mass, temperature=temperature, kind=AIR)
    p.add(walls, radius=r, mass=mass, temperature=temperature, kind=WALL)
    grid = bin_particles(p, box, 1.5 * r)
    wkind = WEIGHTS[weight] if isinstance(weight, str) else int(weight)
    out = pair_pass(p, grid, box, open_face, c_dis, c_int, 0.0, 0.0, wkind)
    rows = np.flatnonzero(p.kind == AIR)
    acc = np.empty((len(air), 3))
    acc[p.id[rows]] = out.acc[rows]  # ids 0..N-1 are the air rows in input order
    box = np.asarray(box, np.float64)
    for face in range(6):
        axis, upper = divmod(face, 2)
        if open_face[face] or periodic[axis]:
            continue
        d_b = box[axis] - air[:, axis] if upper else air[:, axis]
        inside = d_b < r
        push = c_int * (r / np.maximum(d_b[inside], 1e-12 * r) - 1.0) / mass
        acc[inside, axis] += -push if upper else push
    return acc


def _max_norm(a: np.ndarray) -> float:
    return float(np.sqrt(np.einsum("ij,ij->i", a, a).max())) if len(a) else 0.0


def _inputs(scene: Scene, lattice: Lattice) -> dict:
    """Everything the settled atmosphere depends on (the cache key)."""
    a, m = scene.air, scene.model
    return {
        "version": ALGORITHM_VERSION,
        "cells": [int(c) for c in lattice.cells],
        "spacing": float(lattice.spacing),
        "r_air": float(lattice.r_air),
        "walls": list(lattice.walls),
        "mass": float(a.mass),
        "temperature": float(a.temperature),
        "spacing_factor": float(a.spacing_factor),
        "k": float(m.k),
        "weight": m.weight,
        "c_int": float(m.c_int),
        "tolerance": float(a.settle_tolerance),
        "perturbation": float(a.perturbation),
        "seed": int(scene.scene.seed),
    } | ({} if a.packing == "disordered" else {"packing": a.packing})  # older caches stay valid


def settle_atmosphere(scene: Scene, lattice: Lattice | None = None, rng=None, *, cache_dir=None,
                      progress: bool = False, max_iter: int = 500_000,
                      params: FireParams | None = None) -> SettleResult:
    """The settled air of `scene`'s domain (see the module docstring).

    lattice : the scene's §4 lattice (default `lattice_for(scene)`).
    rng : accepted for symmetry with the other set-up steps but not drawn from: the
        perturbation comes from its own stream of `scene.scene.seed`, so that a settle read from
        the cache and a fresh one are identical and the run's random stream does not depend on
        whether the cache was hit.
    cache_dir : folder of the cache (default `$KAZAKAMI_CACHE` or `~/.cache/kazakami/settled`);
        `False` disables caching.
    progress : show a tqdm progress bar.

    With `air.settle = "none"` the lattice is returned as it is (the paper's behaviour).
    """
    del rng  # see the docstring
    t0 = time.perf_counter()
    lattice = lattice if lattice is not None else lattice_for(scene)
    air0, walls = lattice.positions()
    box = np.array(lattice.size, np.float64)
    of = open_faces(lattice)
    a, m = scene.air, scene.model
    r = lattice.r_air
    check = dict(r=r, mass=a.mass, temperature=a.temperature, box=box, open_face=of,
                 c_dis=a.spacing_factor, c_int=m.c_int, weight=m.weight)

    if a.settle == "none":
        acc = pair_pass_accelerations(air0, walls, **check)
        return SettleResult(air0, walls, 0, 0, _max_norm(acc), time.perf_counter() - t0, False,
                            lattice_air=len(air0))

    inputs = _inputs(scene, lattice)
    folder = _cache.resolve_cache_dir(cache_dir)
    path = _cache.path_for(folder, inputs) if folder is not None else None
    if path is not None and path.exists():
        got = _cache.load(path, inputs)
        if got is not None:
            return SettleResult(got["air_position"], got["wall_position"], int(got["iterations"]),
                                int(got["removed"]), float(got["max_acceleration"]),
                                time.perf_counter() - t0, True, lattice_air=len(air0),
                                cache_path=str(path))

    gen = np.random.default_rng(np.random.SeedSequence([int(scene.scene.seed), SEED_STREAM]))
    x = start_positions(a.packing, lattice)
    x = x + gen.uniform(-1.0, 1.0, x.shape) * (a.perturbation * lattice.spacing)
    relaxer = Relaxer(r, a.mass, a.spacing_factor, m.c_int, m.weight, box, of, fixed=walls,
                      params=params)
    tol = float(a.settle_tolerance)
    bar = _progress_bar(progress, len(x))
    ids = np.arange(len(x))
    iterations = 0
    try:
        for _ in range(4):  # the pair pass has the last word; the kernels agree to round-off
            res = relaxer.relax(x, tol, max_iter=max_iter - iterations, progress=bar)
            iterations += res.iterations
            x, ids = res.x, ids[res.kept]
            amax = _max_norm(pair_pass_accelerations(x, walls, **check))
            if amax < tol or iterations >= max_iter:
                break
    finally:
        if bar is not None:
            bar.close()
    order = np.argsort(ids, kind="stable")
    x = np.ascontiguousarray(x[order])
    converged = amax < tol
    result = SettleResult(x, walls, iterations, len(air0) - len(x), amax,
                          time.perf_counter() - t0, False, lattice_air=len(air0))
    if not converged:
        warnings.warn(f"settle: largest acceleration {amax:.3g} still above the tolerance {tol} "
                      f"after {iterations} force evaluations; not cached", RuntimeWarning,
                      stacklevel=2)
    elif path is not None:
        _cache.save(path, inputs, air_position=x, wall_position=walls,
                    iterations=np.int64(iterations), removed=np.int64(result.removed),
                    max_acceleration=np.float64(amax), seconds=np.float64(result.seconds))
        result.cache_path = str(path)
    return result


def _progress_bar(enabled: bool, n: int):
    """A callable for `Relaxer.relax` that drives a tqdm bar, or None."""
    if not enabled:
        return None
    bar = progress_bar(desc=f"settle {n:,} air", unit="eval", mininterval=0.5)

    class _Bar:
        def __call__(self, it, amax, n_alive):
            bar.update(1)
            if it % 25 == 0:
                bar.set_postfix_str(f"max|a| {amax:.3g}, air {n_alive:,}", refresh=False)

        def close(self):
            bar.close()

    return _Bar()
