"""Small hand-made states for boundary-rule tests."""

import numpy as np

from kazakami.boundaries import StepContext
from kazakami.lattice import lattice_for
from kazakami.particles import Particles
from kazakami.physics.pair_pass import PairResult
from kazakami.scene import validate_scene

R_AIR = 0.172765


def scene(boundary, **tables):
    return validate_scene({"domain": {"size": [4.0, 4.0, 4.0]}, "boundary": boundary,
                           "air": {"settle": "none"}, **tables})


def context(scene_, particles, density=None, u_avg=None, n_air_init=10_000, seed=0):
    lat = lattice_for(scene_)
    n = particles.n
    pair = PairResult(max(n, 1))
    pair.density[:n] = 0.5 if density is None else density
    pair.u_avg[:n] = particles.velocity if u_avg is None else u_avg
    return StepContext(particles, pair, np.array(lat.size), np.random.default_rng(seed),
                       n_air_init, R_AIR, 0.025, 288.0, 0.0, 0.01), np.array(lat.size)


def particles(positions, velocities, **kw):
    p = Particles()
    p.add(np.asarray(positions, float), velocity=np.asarray(velocities, float), radius=R_AIR, **kw)
    return p
