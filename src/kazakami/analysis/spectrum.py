"""The stiffness limit against the integrator's true stability edge (SPEC §3; docs/model.md).

The step's stiffness limit `c_stiff sqrt(min m_i / K_i)`, `K_i = sum_j c_int |dw/dd|`, is a
scalar Gershgorin bound. Semi-implicit Euler on a linear system is stable while
`omega_max dt < 2`, `omega_max^2` the largest eigenvalue of `M^-1/2 H M^-1/2`, `H` the Hessian
of the repulsion's potential: per pair `k rr^T - (F/d)(I - rr^T)` with `k = c_int / R` and
`F = c_int (1 - d/R)` (linear weight), wall particles fixed, and each open face's virtual
neighbour a spring `c_int / (2 r)` to the face while it pushes. Brute force with a k-d tree and
scipy's Lanczos solver: for benchmarks and tests, not for the step. Pairs across periodic
faces are left out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import eigsh
from scipy.spatial import cKDTree

from ..faces import axis_of, signed_distance
from ..particles import WALL


@dataclass(frozen=True)
class StabilityEdge:
    """The spectrum of one state: `omega_max` (1/s), the step at the edge `2 / omega_max`, the
    limit's step per unit `c_stiff` (`sqrt(min m/K)`), and `omega_max^2` over the scalar bound
    `max 2 K / m`."""

    particles: int
    omega_max: float
    dt_per_c_stiff: float
    over_bound: float

    @property
    def dt_edge(self) -> float:
        return 2.0 / self.omega_max

    @property
    def c_stiff_edge(self) -> float:
        """The `c_stiff` at which the stiffness limit's step reaches the edge."""
        return self.dt_edge / self.dt_per_c_stiff


def stiffness_hessian(sim) -> tuple[sp.csr_matrix, np.ndarray, np.ndarray]:
    """(H over the active fluid particles, 3N x 3N; their masses; their `K_i`)."""
    p, model = sim.particles, sim.scene.model
    if model.weight != "linear":
        raise ValueError("stiffness_hessian: only model.weight = 'linear' is assembled")
    n = p.n
    pos, rad, pending = p.position[:n], p.radius[:n], p.pending[:n]
    moving = (p.kind[:n] != WALL) & ~pending
    index = np.full(n, -1)
    index[moving] = np.arange(int(moving.sum()))
    pairs = cKDTree(pos).query_pairs(2.0 * float(rad.max()), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    dx = pos[i] - pos[j]
    d = np.linalg.norm(dx, axis=1)
    R = rad[i] + rad[j]
    keep = (d < R) & (d > 0) & ~pending[i] & ~pending[j]
    i, j, dx, d, R = i[keep], j[keep], dx[keep], d[keep], R[keep]
    k = model.c_int / R
    tangential = -model.c_int * (1.0 - d / R) / d
    e = dx / d[:, None]
    rr = e[:, :, None] * e[:, None, :]
    blocks = k[:, None, None] * rr + tangential[:, None, None] * (np.eye(3) - rr)
    rows, cols, vals = [], [], []

    def add(a, b, B):
        r_, c_ = np.meshgrid(np.arange(3), np.arange(3), indexing="ij")
        rows.append((3 * a[:, None, None] + r_).ravel())
        cols.append((3 * b[:, None, None] + c_).ravel())
        vals.append(B.ravel())

    for a, b in ((i, j), (j, i)):
        on = moving[a]
        add(index[a[on]], index[a[on]], blocks[on])  # a wall neighbour only adds to the diagonal
        both = on & moving[b]
        add(index[a[both]], index[b[both]], -blocks[both])
    K = np.zeros(n)
    np.add.at(K, i, k)
    np.add.at(K, j, k)
    c_dis = sim.scene.air.spacing_factor
    for face, is_open in enumerate(sim.open_face):
        if not is_open:
            continue
        axis = axis_of(face)
        d_b = signed_distance(pos, face, sim.box)
        on = moving & (2.0 * rad * c_dis + np.maximum(d_b, 0.0) < 2.0 * rad)
        spring = model.c_int / (2.0 * rad[on])
        K[on] += spring
        rows.append(3 * index[on] + axis)
        cols.append(3 * index[on] + axis)
        vals.append(spring)
    N = 3 * int(moving.sum())
    H = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(N, N))
    return H, p.mass[:n][moving], K[moving]


def stability_edge(sim) -> StabilityEdge:
    """`omega_max` of the current state, against the stiffness limit's scalar bound."""
    H, mass, K = stiffness_hessian(sim)
    s = sp.diags(1.0 / np.sqrt(np.repeat(mass, 3)))
    lam = float(eigsh(s @ H @ s, k=1, which="LA", return_eigenvectors=False, tol=1e-6)[0])
    stiff = K > 0
    return StabilityEdge(
        particles=len(mass), omega_max=math.sqrt(lam),
        dt_per_c_stiff=math.sqrt(float(np.min(mass[stiff] / K[stiff]))),
        over_bound=lam / float(np.max(2.0 * K[stiff] / mass[stiff])))
