"""Per-particle stages of the step (no neighbours): radii from temperature before binning,
buoyancy and radiation after the pair pass, the heating of igniting flames once the step's
length is known. One parallel loop each, over the terms of `kazakami.physics.terms`."""

from __future__ import annotations

from numba import njit, prange

from ..particles import WALL
from .terms import buoyancy, ignition_heating, radiation, radius_from_temperature


@njit(parallel=True, cache=True)
def update_radii(temperature, mass, radius, kind, n, k, T_a, m_air):
    """`r` from `T` for every fluid particle (§3, eq. 7–8); walls keep theirs. Ambient air
    (`T_a`, `m_air`), most of the gas, takes its radius computed once: the same value, without
    a cube root per particle (7.9 to 1.3 ms at 964,549 particles)."""
    r_ambient = radius_from_temperature(m_air, T_a, k)
    for i in prange(n):
        if kind[i] != WALL:
            if temperature[i] == T_a and mass[i] == m_air:
                radius[i] = r_ambient
            else:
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
