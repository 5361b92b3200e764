"""The physical terms of the model (§3), each a small pure function of one pair or particle.

Pair terms take the distance `d` and the interaction range `R = r_i + r_j` (particles interact
when `d < R`). They are compiled by numba and inlined into the pair pass
(`kazakami.physics.pair_pass`), which only loops and sums. Per-particle terms (buoyancy,
radiation, radius) are inlined into the particle pass (`kazakami.physics.particle_pass`).
"""

from __future__ import annotations

import math

from numba import njit

from ..faces import axis_of, distance_to_face, is_lower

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
def viscosity(c_vis, u_sum, u_i, w_real, w_all):
    """Normalised viscosity (eq. 6, SPEC §3 [choice: normalised]), one component:
    `c_vis sum_j w_ij (u_j - u_i) / sum_j w_ij`, from the pair sums `u_sum = sum_j w_ij u_j`
    and `w_real = sum_j w_ij` over the real neighbours (`sum_j w_ij (u_j - u_i) = u_sum -
    u_i w_real`); `w_all` also counts the open faces' virtual neighbours, which move with
    `i` and so add no drag. 0 without neighbours."""
    if w_all <= 0.0:
        return 0.0
    return c_vis * (u_sum - u_i * w_real) / w_all


@njit(inline="always", cache=True)
def conduction(c_con, w, dT):
    """Conduction (eq. 11): `dT_i/dt += c_con w_ij (T_j - T_i)`, fluid neighbours only (§4.5)."""
    return c_con * w * dT


@njit(inline="always", cache=True)
def open_face_support(pos, i, r, box, open_face, c_dis, c_int, wkind):
    """The virtual neighbours of the open faces (§4.5; SPEC §5 [choice, continuity]).

    For each open face, particle `i` (radius `r`, signed distance `d_b`) sees a virtual
    particle of its own radius at signed distance `min(d_b, 0) - 2 r c_dis`, i.e. at distance
    `2 r c_dis + max(d_b, 0)`: a push `c_int w` along the inward normal, fading to nothing at
    `d_b = 2 r (1 - c_dis)`. Returns (fx, fy, fz, sum of the weights, stiffness `K`)."""
    fx = 0.0
    fy = 0.0
    fz = 0.0
    wsum = 0.0
    K = 0.0
    R = 2.0 * r
    for face in range(6):
        if not open_face[face]:
            continue
        axis = axis_of(face)
        lower = is_lower(face)
        d_b = distance_to_face(pos[i, axis], face, box)
        d = 2.0 * r * c_dis + max(d_b, 0.0)
        w = weight(d, R, wkind)
        if w <= 0.0:
            continue
        f = repulsion(c_int, w, d) if lower else -repulsion(c_int, w, d)
        if axis == 0:
            fx += f
        elif axis == 1:
            fy += f
        else:
            fz += f
        wsum += w
        K += c_int * weight_slope(d, R, wkind)
    return fx, fy, fz, wsum, K


@njit(inline="always", cache=True)
def wall_push(d_b, r, c_int):
    """The wall support's push on a fluid particle of radius `r` at distance `d_b` inside a wall
    plane (kazakami's [choice, wall support]): its mirror image across the plane (at `2 d_b`,
    its own radius) with the MPS weight, `c_int (r / d_b - 1)` along the inward normal for
    `d_b < r`, 0 beyond. It grows without bound at the plane, so no finite pressure presses a
    particle through (the one layer of wall particles of §4.5 has holes between its
    particles)."""
    if d_b >= r:
        return 0.0
    return c_int * (r / max(d_b, 1e-12 * r) - 1.0)


@njit(inline="always", cache=True)
def wall_support_step(d_b, r, k):
    """One step of a particle against the wall support (`wall_push`), the push taken
    implicitly (backward Euler), so that no step is too long for it and no particle ever
    reaches the plane.

    `d_b` is where the step would end without the support (signed distance from the plane,
    any value), `k = c_int dt^2 / m`. At or beyond `r` nothing changes; else the end `y` solves
    `y = d_b + k (r / y - 1)`: the positive root of `y^2 - (d_b - k) y - k r = 0`, which lies in
    `(0, r)`. Returns the end distance (the caller derives the speed change from it)."""
    if d_b >= r:
        return d_b
    b = d_b - k
    root = math.sqrt(b * b + 4.0 * k * r)
    return 0.5 * (b + root) if b >= 0.0 else 2.0 * k * r / (root - b)  # no cancellation


@njit(inline="always", cache=True)
def face_impedance_rate(d_b, spacing, c_sound):
    """The damping rate of the outside air's push at an open face (kazakami's "farfield" upwind
    variant): the push is `-gamma u_n` along the inward normal with `gamma = (2 c / s)(1 - d_b /
    s)` for `d_b < s` (full rate outside the face), 0 beyond; `u_n` is the inward normal
    velocity relative to the far-field wind.

    The gas beyond a face is not there, so an open face holds only a fixed pressure and a flow
    through it meets no resistance. Real air outside would answer with its acoustic pressure
    `p = rho c u` (the plane-wave impedance: what a non-reflecting boundary imposes). Spread
    over the first layer of particles (area `s^2`, mass `rho s^3`, the ramp integrates to one
    layer) it is this rate: gas pushed out or drawn in at `u_n` feels the inertia of the air it
    would move. At the default factor `gamma dt` is 4–11 in a full-resolution step, so it is
    integrated exactly (`face_impedance_decay`), not as a force."""
    if d_b >= spacing:
        return 0.0
    return 2.0 * c_sound / spacing * (1.0 - max(d_b, 0.0) / spacing)


@njit(inline="always", cache=True)
def face_impedance_decay(u_n, d_b, spacing, c_sound, dt):
    """`u_n` after `dt` of `du_n/dt = -gamma u_n` alone: `u_n exp(-gamma dt)`, stable and
    without overshoot for any step (an explicit update flips the sign for `gamma dt > 1` and
    grows for `gamma dt > 2`)."""
    return u_n * math.exp(-face_impedance_rate(d_b, spacing, c_sound) * dt)


@njit(inline="always", cache=True)
def buoyancy(temperature, c_buo, gravity, T_a):
    """Buoyant acceleration (eq. 10), along +y: `c_buo g (T - T_a) / T_a` (force / m)."""
    return c_buo * gravity * (temperature - T_a) / T_a


@njit(inline="always", cache=True)
def radiation(temperature, c_rad, T_a, T_max):
    """Radiative cooling (eq. 12): `dT/dt = -c_rad ((T - T_a) / (T_max - T_a))^4` for T > T_a."""
    theta = max(temperature - T_a, 0.0) / (T_max - T_a)
    return -c_rad * theta**4


@njit(inline="always", cache=True)
def ignition_heating(temperature, rate, target, tdot, dt):
    """Heating of an igniting flame ([choice], `kazakami.explosions`): `rate` K/s on top of the
    other terms `tdot`, but no more than lands the step exactly on `target`."""
    return max(min(rate, (target - temperature) / dt - tdot), 0.0)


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
