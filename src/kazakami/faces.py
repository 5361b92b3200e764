"""Face geometry of the box, the bottom layer every other module may import.

Faces are numbered in `FACE_NAMES` order (x-, x+, y-, y+, z-, z+): face `f` lies on axis
`axis_of(f)`, at 0 when `is_lower(f)` and at the box length otherwise. `d_b` is the signed
distance of a point from a face, positive inside the domain (SPEC §5).

The scalar helpers are `register_jitable`: numba kernels call them (compiled inline, so a kernel
that uses them computes exactly what the written-out arithmetic did) and plain Python calls them
on numbers or, where noted, on numpy arrays.
"""

from __future__ import annotations

import numpy as np
from numba.extending import register_jitable

FACE_NAMES = ("x-", "x+", "y-", "y+", "z-", "z+")
FACE_INDEX = {name: i for i, name in enumerate(FACE_NAMES)}
PARTNER = {"x-": "x+", "x+": "x-", "y-": "y+", "y+": "y-", "z-": "z+", "z+": "z-"}


@register_jitable
def axis_of(face):
    """The axis (0 x, 1 y, 2 z) that `face` is normal to (face numbers or an array of them)."""
    return face // 2


@register_jitable
def is_lower(face):
    """Whether `face` lies at 0 of its axis (x-, y-, z-) rather than at the box length."""
    return face % 2 == 0


@register_jitable
def inward(face):
    """The inward normal's sign along the face's axis: +1 on a lower face, -1 on an upper one."""
    return 1.0 if face % 2 == 0 else -1.0


@register_jitable
def plane_of(face, box):
    """The face's coordinate along its axis: 0 or the box length."""
    return 0.0 if face % 2 == 0 else box[face // 2]


@register_jitable
def distance_to_face(x, face, box):
    """`d_b` of a point whose coordinate along the face's axis is `x` (a number or an array)."""
    return x if face % 2 == 0 else box[face // 2] - x


def opposite(face: int) -> int:
    return face ^ 1


def signed_distance(position: np.ndarray, face: int, box) -> np.ndarray:
    """`d_b` of points (N, 3) from `face`, positive inside."""
    return distance_to_face(position[..., axis_of(face)], face, box)


def signed_distances(position: np.ndarray, faces: np.ndarray, box) -> np.ndarray:
    """`d_b` of points (N, 3) each from its own face of `faces` (N,)."""
    axis = axis_of(faces)
    x = position[np.arange(len(faces)), axis]
    return np.where(is_lower(faces), x, np.asarray(box)[axis] - x)


def inward_normal(face: int) -> np.ndarray:
    n = np.zeros(3)
    n[axis_of(face)] = inward(face)
    return n


def place_at_distance(position: np.ndarray, face: int, box, d_b) -> None:
    """Move points (in place) along the face normal so that their `d_b` equals `d_b`."""
    position[..., axis_of(face)] = distance_to_face(d_b, face, box)


def inside_rectangle(position: np.ndarray, face: int, box) -> np.ndarray:
    """Whether points project inside the face's rectangle (tangential coordinates in range)."""
    ok = np.ones(position.shape[:-1], bool)
    for axis in range(3):
        if axis != axis_of(face):
            ok &= (position[..., axis] >= 0.0) & (position[..., axis] <= box[axis])
    return ok
