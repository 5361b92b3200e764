"""The mechanical energy of a state, for stability checks of the time step (SPEC §3).

With viscosity, conduction, radiation and buoyancy off the model is conservative: total energy =
kinetic + the repulsion's potential + the wall support's potential. For the linear weight a
pair at distance `d < R = r_i + r_j` holds `c_int R (1 - d/R)^2 / 2` (its force, `c_int (1 -
d/R)`, is minus the slope); a fluid particle at `d_b < r` from a wall plane holds
`c_int (r ln(r/d_b) - r + d_b)` (its push `c_int (r/d_b - 1)`, `physics.terms.wall_push`).
Brute force with a k-d tree: slow and obvious, for benchmarks and tests, not for the step.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..faces import signed_distance
from ..particles import WALL


def kinetic_energy(particles) -> float:
    """`sum m u^2 / 2` over the fluid (walls do not move)."""
    p = particles
    fluid = p.kind[: p.n] != WALL
    u = p.velocity[: p.n][fluid]
    return float(0.5 * np.sum(p.mass[: p.n][fluid] * np.einsum("ij,ij->i", u, u)))


def potential_energy(particles, box, wall_face, c_int: float) -> float:
    """Repulsion (linear weight) of every pair with a fluid particle in it, plus the wall
    support of the fluid at each face with `wall_face` (6 bools, x- x+ y- y+ z- z+)."""
    p = particles
    n = p.n
    pos, r, kind = p.position[:n], p.radius[:n], p.kind[:n]
    pairs = cKDTree(pos).query_pairs(2.0 * float(r.max()), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    keep = (kind[i] != WALL) | (kind[j] != WALL)
    i, j = i[keep], j[keep]
    d = np.linalg.norm(pos[i] - pos[j], axis=1)
    R = r[i] + r[j]
    near = d < R
    energy = float(np.sum(c_int * R[near] / 2.0 * (1.0 - d[near] / R[near]) ** 2))
    fluid = kind != WALL
    rf = r[fluid]
    for face in np.flatnonzero(wall_face):
        d_b = signed_distance(pos[fluid], face, box)
        close = d_b < rf
        g = np.maximum(d_b[close], 1e-12 * rf[close])
        energy += float(np.sum(c_int * (rf[close] * np.log(rf[close] / g) - rf[close] + g)))
    return energy


def mechanical_energy(sim) -> float:
    """Kinetic plus potential energy of a `Simulation`'s state (linear weight)."""
    return kinetic_energy(sim.particles) + potential_energy(
        sim.particles, sim.box, sim.wall_face, sim.scene.model.c_int)
