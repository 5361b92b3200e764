"""The outside air's answer at the open faces of the "farfield" upwind variant (issue 13).

An open face holds a fixed pressure, so a flow through it meets no resistance: an explosion's
push leaves the box too easily (flames with it), and the momentum the push gives the box
stays, because upwind inflow copies it back in. Real air outside would answer a *change* of
the flow through the face with its acoustic pressure `rho c (u_n - u_mean)`, the plane-wave
impedance of a non-reflecting boundary, where `u_mean` is the normal flow the face has carried
lately: a running mean over `impedance_time` on patches of the face (side `patch`). A steady
flow, a wind or a rising plume, passes freely; a sudden push or pull is resisted as by the air
it would have to move. The push itself is `terms.face_impedance`, spread over the first layer of
particles. The means start at the far-field wind (`air.velocity`), and are part of a
checkpoint. docs/upwind.md gives the measurements that chose the defaults.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..particles import WALL
from ..physics.terms import face_impedance


def _tangents(axis: int) -> tuple[int, int]:
    return tuple(a for a in range(3) if a != axis)


@njit(parallel=True, cache=True)
def add_face_impedance(position, velocity, temperature, kind, pending, n, box, faces, dims,
                       offsets, means, patch, spacing, c_sound, free_rise, T_a, acc):
    """Add `terms.face_impedance` of each face with `faces[f]` to `acc`, in place, for
    non-pending fluid particles: `u_n` is measured against the mean of the particle's patch
    (`means[offsets[f] + i dims[f, 1] + j]`, patch (i, j) along the face's two tangents)."""
    for p in prange(n):
        if kind[p] == WALL or pending[p]:
            continue
        for f in range(6):
            if not faces[f]:
                continue
            a = f // 2
            sign = 1.0 if f % 2 == 0 else -1.0
            d_b = position[p, a] if f % 2 == 0 else box[a] - position[p, a]
            if d_b >= spacing or (free_rise and f == 3 and temperature[p] > T_a):
                continue
            t1 = 1 if a == 0 else 0
            t2 = 1 if a == 2 else 2
            i = min(max(int(position[p, t1] / patch), 0), dims[f, 0] - 1)
            j = min(max(int(position[p, t2] / patch), 0), dims[f, 1] - 1)
            u_n = sign * velocity[p, a] - means[offsets[f] + i * dims[f, 1] + j]
            acc[p, a] += sign * face_impedance(u_n, d_b, spacing, c_sound)


class FaceImpedance:
    """The running means of the normal flow per face patch, and the push they set."""

    def __init__(self, faces, box, spacing: float, c_sound: float, patch: float, time: float,
                 wind, outflow_only: bool = False, free_rise: bool = False, T_a: float = 288.0):
        self.outflow_only = outflow_only
        self.free_rise, self.T_a = free_rise, float(T_a)
        self.faces = np.zeros(6, np.bool_)
        self.faces[list(faces)] = True
        self.box = np.asarray(box, np.float64)
        self.spacing, self.c_sound = float(spacing), float(c_sound)
        self.patch, self.time = float(patch), float(time)
        self.dims = np.ones((6, 2), np.int64)
        for f in range(6):
            t1, t2 = _tangents(f // 2)
            self.dims[f] = [max(1, math.ceil(self.box[t] / self.patch)) for t in (t1, t2)]
        sizes = self.dims[:, 0] * self.dims[:, 1] * self.faces
        self.offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        self.means = np.empty(int(sizes.sum()))
        self.far = np.zeros(6)  # the far-field wind's inward normal component per face
        for f in np.flatnonzero(self.faces):
            self.far[f] = (1.0 if f % 2 == 0 else -1.0) * float(wind[f // 2])
            self._of(f)[:] = self.far[f]

    def _of(self, f: int) -> np.ndarray:
        size = self.dims[f, 0] * self.dims[f, 1]
        return self.means[self.offsets[f]: self.offsets[f] + size]

    def add_to(self, particles, acc) -> None:
        """Add the faces' push to `acc` (rows [0, n) of the particles)."""
        p = particles
        add_face_impedance(p.position, p.velocity, p.temperature, p.kind, p.pending, p.n,
                           self.box, self.faces, self.dims, self.offsets, self.means, self.patch,
                           self.spacing, self.c_sound, self.free_rise, self.T_a, acc)

    def update(self, particles, rows, dt: float) -> None:
        """Move each patch's mean toward the mean inward velocity of the non-pending fluid
        particles within one spacing of the face (`rows`: candidates, e.g. the near-face
        shell) over this step of `dt`; a patch without such particles keeps its mean."""
        p = particles
        rows = rows[(p.kind[rows] != WALL) & ~p.pending[rows]]
        pos, vel = p.position[rows], p.velocity[rows]
        rate = min(dt / self.time, 1.0)
        for f in np.flatnonzero(self.faces):
            a, sign = f // 2, (1.0 if f % 2 == 0 else -1.0)
            d_b = pos[:, a] if f % 2 == 0 else self.box[a] - pos[:, a]
            layer = d_b < self.spacing
            t1, t2 = _tangents(a)
            n1, n2 = self.dims[f]
            i = np.clip((pos[layer, t1] / self.patch).astype(np.int64), 0, n1 - 1)
            j = np.clip((pos[layer, t2] / self.patch).astype(np.int64), 0, n2 - 1)
            cell = i * n2 + j
            count = np.bincount(cell, minlength=n1 * n2)
            total = np.bincount(cell, weights=sign * vel[layer, a], minlength=n1 * n2)
            mean = self._of(f)
            seen = count > 0
            mean[seen] += rate * (total[seen] / count[seen] - mean[seen])
            if self.outflow_only:
                np.minimum(mean, self.far[f], out=mean)

    def state(self) -> list[float]:
        return self.means.tolist()

    def restore(self, values) -> None:
        self.means[:] = np.asarray(values, np.float64)
