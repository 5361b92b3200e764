"""The face geometry the rules use, kept under this name for the rules' tests: it lives in
`kazakami.faces`, below every subsystem."""

from ..faces import (  # noqa: F401
    FACE_INDEX,
    FACE_NAMES,
    axis_of,
    distance_to_face,
    inside_rectangle,
    inward,
    inward_normal,
    is_lower,
    opposite,
    place_at_distance,
    signed_distance,
    signed_distances,
)
