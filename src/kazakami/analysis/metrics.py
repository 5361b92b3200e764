"""The comparison metrics as small pure numpy functions of particle arrays.

Conventions: ``position`` and ``velocity`` are (N, 3), ``direction`` d is a unit 3-vector,
the region is the box [``lower``, ``upper``]; ``lower`` is 0 unless the runs are aligned on
their explosions (each run translated into the first one's coordinates, ``common_box``).
An empty selection gives nan (not 0), so that time averages skip frames without flames.
"""

from __future__ import annotations

import numpy as np

AXES = {"x": 0, "y": 1, "z": 2}
UP = np.array([0.0, 1.0, 0.0])  # buoyant rise, against gravity (-y)
KIND_AIR, KIND_FLAME, KIND_WALL = 0, 1, 2


def parse_direction(spec) -> np.ndarray:
    """``"x+"``, ``"y-"``, ... or three numbers -> unit vector.

    Raises ``ValueError`` for anything else (or a zero vector).
    """
    if isinstance(spec, str):
        text = spec.strip().lower()
        if len(text) == 2 and text[0] in AXES and text[1] in "+-":
            d = np.zeros(3)
            d[AXES[text[0]]] = 1.0 if text[1] == "+" else -1.0
            return d
        raise ValueError(f"bad direction {spec!r}: expected x+, x-, y+, y-, z+ or z-")
    d = np.asarray(spec, np.float64)
    norm = np.linalg.norm(d) if d.shape == (3,) else 0.0
    if not norm > 0 or not np.isfinite(norm):
        raise ValueError(f"bad direction {spec!r}: expected a non-zero 3-vector")
    return d / norm


def explosion_direction(counts, velocities) -> np.ndarray:
    """d = sum_e count_e v_e / |sum_e count_e v_e|, or +y when that sum is zero."""
    counts = np.asarray(counts, np.float64).reshape(-1)
    velocities = np.asarray(velocities, np.float64).reshape(-1, 3)
    total = (counts[:, None] * velocities).sum(axis=0)
    norm = np.linalg.norm(total)
    return total / norm if norm > 0 else UP.copy()


def common_region(sizes) -> np.ndarray:
    """U = min_i L_i per axis: the intersection of the boxes [0, L_i]."""
    return np.min(np.asarray(sizes, np.float64).reshape(-1, 3), axis=0)


def common_box(sizes, shifts) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) of the intersection of the translated boxes [s_i, s_i + L_i].

    With every shift 0 this is ([0, 0, 0], ``common_region(sizes)``). The region is empty
    on an axis where lower >= upper.
    """
    sizes = np.asarray(sizes, np.float64).reshape(-1, 3)
    shifts = np.asarray(shifts, np.float64).reshape(-1, 3)
    return np.max(shifts, axis=0), common_region(shifts + sizes)


def inside(position, upper, lower=0.0) -> np.ndarray:
    """Mask of the rows with L_k <= p_k <= U_k on every axis k (L = ``lower``)."""
    p = np.asarray(position)
    return np.all((p >= np.asarray(lower)) & (p <= np.asarray(upper)), axis=1)


def groups(kind, pending, position, upper, lower=0.0) -> tuple[np.ndarray, np.ndarray]:
    """Masks (flames, air) of the particles in the region [``lower``, U].

    Air is kind 0 and not pending: pending inflow particles wait outside the flow and would
    bias the mean air velocity. Walls (kind 2) are in neither group.
    """
    in_region = inside(position, upper, lower)
    flames = (kind == KIND_FLAME) & in_region
    air = (kind == KIND_AIR) & ~np.asarray(pending, bool) & in_region
    return flames, air


def backflow_index(velocity, direction) -> float:
    """B = #{flames with v . d < 0} / #flames; nan without flames.

    Noise alone gives B ~ 0.5 for a stalled cloud, so read it beside the flame front.
    """
    v = np.asarray(velocity, np.float64).reshape(-1, 3)
    if len(v) == 0:
        return float("nan")
    return float(np.count_nonzero(v @ direction < 0) / len(v))


def flame_front(position, direction, percentile: float = 90.0) -> tuple[float, float]:
    """(mean, percentile) of s = p . d over the flames; (nan, nan) without flames."""
    p = np.asarray(position, np.float64).reshape(-1, 3)
    if len(p) == 0:
        return float("nan"), float("nan")
    s = p @ direction
    return float(s.mean()), float(np.percentile(s, percentile))


def mean_velocity(velocity) -> np.ndarray:
    """u = (1/N) sum_i v_i, a 3-vector; nan-filled when N = 0."""
    v = np.asarray(velocity, np.float64).reshape(-1, 3)
    if len(v) == 0:
        return np.full(3, np.nan)
    return v.mean(axis=0)


def voxel_shape(upper, voxel: float) -> tuple[int, int, int]:
    """Voxels per axis of a region of sides U, n_k = ceil(U_k / h): the last partial voxel
    counts."""
    if not voxel > 0:
        raise ValueError(f"voxel side must be positive, got {voxel}")
    n = np.ceil(np.asarray(upper, np.float64) / voxel - 1e-9).astype(int)
    return tuple(int(v) for v in np.maximum(n, 1))


def temperature_field(position, temperature, ambient: float, upper, voxel: float,
                      lower=0.0) -> np.ndarray:
    """F(v) = sum over particles in voxel v of (T - T_a), flattened over ``voxel_shape``.

    The grid starts at ``lower``: voxel v = floor((p - lower) / h) per axis; a particle exactly
    on the far face U goes into the last voxel. Particles outside [lower, U] are left out.
    """
    lower = np.asarray(lower, np.float64)
    shape = voxel_shape(np.asarray(upper, np.float64) - lower, voxel)
    p = np.asarray(position, np.float64).reshape(-1, 3)
    keep = inside(p, upper, lower)
    cells = np.floor((p[keep] - lower) / voxel).astype(np.int64)
    cells = np.minimum(cells, np.array(shape) - 1)
    flat = np.ravel_multi_index(cells.T, shape)
    excess = np.asarray(temperature, np.float64)[keep] - ambient
    return np.bincount(flat, weights=excess, minlength=int(np.prod(shape)))


def discrepancy(field, reference) -> float:
    """D = sum|F - F_ref| / (sum|F| + sum|F_ref|) in [0, 1]; 0 when both are empty.

    0 for identical fields, 1 for fields with disjoint support (of one sign).
    """
    field = np.asarray(field, np.float64)
    reference = np.asarray(reference, np.float64)
    scale = np.abs(field).sum() + np.abs(reference).sum()
    if scale == 0:
        return 0.0
    return float(np.abs(field - reference).sum() / scale)


def time_average(times, values, after: float) -> float:
    """Mean of the finite values at times t >= after; nan when there are none."""
    times = np.asarray(times, np.float64)
    values = np.asarray(values, np.float64)
    # a frame time like 0.5 may be stored as 0.49999999; do not drop it from the window
    keep = (times >= after - 1e-9) & np.isfinite(values)
    return float(values[keep].mean()) if keep.any() else float("nan")

