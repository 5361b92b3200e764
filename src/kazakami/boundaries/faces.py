"""Face geometry shared by every boundary rule.

Faces are numbered in `FACE_NAMES` order (x-, x+, y-, y+, z-, z+): face `f` lies on axis
`f // 2`, at 0 when `f` is even and at the box length when odd. `d_b` is the signed distance of a
point from a face, positive inside the domain (SPEC §5).
"""

from __future__ import annotations

import numpy as np

from ..scene.schema import FACE_NAMES

FACE_INDEX = {name: i for i, name in enumerate(FACE_NAMES)}


def axis_of(face: int) -> int:
    return face // 2


def signed_distance(position: np.ndarray, face: int, box) -> np.ndarray:
    """`d_b` of points (N, 3) from `face`, positive inside."""
    axis = face // 2
    x = position[..., axis]
    return x if face % 2 == 0 else box[axis] - x


def inward_normal(face: int) -> np.ndarray:
    n = np.zeros(3)
    n[face // 2] = 1.0 if face % 2 == 0 else -1.0
    return n


def opposite(face: int) -> int:
    return face ^ 1


def place_at_distance(position: np.ndarray, face: int, box, d_b) -> None:
    """Move points (in place) along the face normal so that their `d_b` equals `d_b`."""
    axis = face // 2
    position[..., axis] = d_b if face % 2 == 0 else box[axis] - d_b


def inside_rectangle(position: np.ndarray, face: int, box) -> np.ndarray:
    """Whether points project inside the face's rectangle (tangential coordinates in range)."""
    ok = np.ones(position.shape[:-1], bool)
    for axis in range(3):
        if axis != face // 2:
            ok &= (position[..., axis] >= 0.0) & (position[..., axis] <= box[axis])
    return ok
