"""The physical terms of the model (§3), each a small pure function of one pair or particle.

Pair terms take the distance `d` and the interaction range `R = r_i + r_j` (particles interact
when `d < R`). They are compiled by numba and inlined into the pair pass
(`kazakami.physics.pair_pass`), which only loops and sums. Per-particle terms (buoyancy,
radiation, radius) are inlined into the particle pass (`kazakami.physics.particle_pass`).
"""

from __future__ import annotations

import math

from numba import njit

LINEAR, MPS = 0, 1
WEIGHTS = {"linear": LINEAR, "mps": MPS}


@njit(inline="always", cache=True)
def weight(d, R, kind):
    """Weight `w_ij` (eq. 5, lost in the text; SPEC §3 [choice]).

    linear: `w = 1 - d / R`; mps: `w = R / d - 1`; zero for `d >= R`.
    """
    if d >= R:
        return 0.0
    if kind == MPS:
        return R / max(d, 1e-12 * R) - 1.0
    return 1.0 - d / R


@njit(inline="always", cache=True)
def weight_slope(d, R, kind):
    """`|dw/dd|`, used for the repulsive stiffness `K_i` (SPEC §3): 1/R or R/d²."""
    if d >= R:
        return 0.0
    if kind == MPS:
        dd = max(d, 1e-12 * R)
        return R / (dd * dd)
    return 1.0 / R


@njit(inline="always", cache=True)
def repulsion(c_int, w, d):
    """Repulsion magnitude along `(x_i - x_j)/d` (eq. 9): `c_int w_ij`."""
    return c_int * w


@njit(inline="always", cache=True)
def viscous_sum(w, du):
    """One neighbour's contribution `w_ij (u_j - u_i)` to the viscosity (eq. 6); the pair pass
    divides the sum by `sum_j w_ij` and multiplies by `c_vis` [choice: normalised]."""
    return w * du


@njit(inline="always", cache=True)
def conduction(c_con, w, dT):
    """Conduction (eq. 11): `dT_i/dt += c_con w_ij (T_j - T_i)`, fluid neighbours only (§4.5)."""
    return c_con * w * dT


@njit(inline="always", cache=True)
def face_distance(pos, i, face, box):
    """(axis, inward sign, `d_b`) of particle `i` for face `face` (x-, x+, y-, y+, z-, z+)."""
    axis = face // 2
    if face % 2 == 0:
        return axis, 1.0, pos[i, axis]
    return axis, -1.0, box[axis] - pos[i, axis]


@njit(inline="always", cache=True)
def open_face_support(d_b, r, c_dis, wkind):
    """The virtual neighbour of an open face (§4.5; SPEC §5 [choice, continuity]): same radius,
    at signed distance `min(d_b, 0) - 2 r c_dis`, so at distance `2 r c_dis + max(d_b, 0)`.
    Returns (distance, range `2 r`, weight); the weight is 0 beyond `d_b = 2 r (1 - c_dis)`."""
    d = 2.0 * r * c_dis + max(d_b, 0.0)
    R = 2.0 * r
    return d, R, weight(d, R, wkind)


@njit(inline="always", cache=True)
def buoyancy(temperature, c_buo, gravity, T_a):
    """Buoyant acceleration (eq. 10), along +y: `c_buo g (T - T_a) / T_a` (force / m)."""
    return c_buo * gravity * (temperature - T_a) / T_a


@njit(inline="always", cache=True)
def radiation(temperature, c_rad, T_a, T_max):
    """Radiative cooling (eq. 12): `dT/dt = -c_rad ((T - T_a) / (T_max - T_a))^4` for T > T_a."""
    theta = max(temperature - T_a, 0.0) / (T_max - T_a)
    return -c_rad * theta**4


def radiation_exact(T0, t, c_rad, T_a, T_max):
    """Exact solution of the radiation ODE alone, for tests:
    `theta(t) = (theta0^-3 + 3 c_rad t / (T_max - T_a))^(-1/3)`."""
    theta0 = (T0 - T_a) / (T_max - T_a)
    theta = (theta0**-3 + 3.0 * c_rad * t / (T_max - T_a)) ** (-1.0 / 3.0)
    return T_a + theta * (T_max - T_a)


@njit(cache=True)
def radius_from_temperature(mass, temperature, k):
    """Radius (eq. 7–8): `V = k m T`, `r = (3V / 4π)^(1/3)` (scalars or arrays)."""
    return (3.0 * k * mass * temperature / (4.0 * math.pi)) ** (1.0 / 3.0)


def rest_density(spacing_factor: float, weight_name: str) -> float:
    """`rho_0`: the number density of an interior particle of the initial lattice (§5):
    six neighbours at `s = 2 r c_dis`, the next shell (`s √2`) out of range."""
    if spacing_factor * math.sqrt(2.0) < 1.0:
        raise ValueError("spacing_factor too small: second neighbours would interact")
    w = 1.0 - spacing_factor if weight_name == "linear" else 1.0 / spacing_factor - 1.0
    return 6.0 * w
