"""Per-particle stages of the step (no neighbours): radii from temperature before binning,
buoyancy and radiation after the pair pass, the heating of igniting flames once the step's
length is known. One parallel loop each, over the terms of `kazakami.physics.terms`."""

from __future__ import annotations

from numba import njit, prange

from ..particles import WALL
from .terms import buoyancy, face_impedance, ignition_heating, radiation, radius_from_temperature


@njit(parallel=True, cache=True)
def update_radii(temperature, mass, radius, kind, n, k):
    """`r` from `T` for every fluid particle (§3, eq. 7–8); walls keep theirs."""
    for i in prange(n):
        if kind[i] != WALL:
            radius[i] = radius_from_temperature(mass[i], temperature[i], k)


@njit(parallel=True, cache=True)
def add_particle_terms(temperature, kind, pending, n, acc, tdot, c_buo, gravity, T_a, c_rad,
                       T_max):
    """Add buoyancy (eq. 10, +y) to `acc` and radiation (eq. 12) to `tdot`, in place, for
    non-pending fluid particles."""
    for i in prange(n):
        if kind[i] == WALL or pending[i]:
            continue
        T = temperature[i]
        acc[i, 1] += buoyancy(T, c_buo, gravity, T_a)
        tdot[i] += radiation(T, c_rad, T_a, T_max)


@njit(parallel=True, cache=True)
def add_face_impedance(position, velocity, kind, pending, n, box, faces, u_far, spacing,
                       c_sound, inflow_only, acc):
    """Add the outside air's push (`terms.face_impedance`) of each face with `faces[f]` to
    `acc`, in place, for non-pending fluid particles; `u_far` is the far-field wind."""
    for i in prange(n):
        if kind[i] == WALL or pending[i]:
            continue
        for f in range(6):
            if not faces[f]:
                continue
            a = f // 2
            sign = 1.0 if f % 2 == 0 else -1.0
            d_b = position[i, a] if f % 2 == 0 else box[a] - position[i, a]
            u_n = sign * (velocity[i, a] - u_far[a])
            if inflow_only and u_n < 0.0:
                continue
            acc[i, a] += sign * face_impedance(u_n, d_b, spacing, c_sound)


@njit(parallel=True, cache=True)
def add_ignition_heating(temperature, heat_rate, heat_target, tdot, n, dt):
    """Add the heating of igniting flames to `tdot` for a step of `dt`; a flame that has reached
    its target stops heating (its `heat_rate` is set to 0)."""
    for i in prange(n):
        if heat_rate[i] > 0.0:
            if temperature[i] >= heat_target[i]:
                heat_rate[i] = 0.0
            else:
                tdot[i] += ignition_heating(temperature[i], heat_rate[i], heat_target[i],
                                            tdot[i], dt)
