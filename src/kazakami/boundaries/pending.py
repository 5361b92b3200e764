"""The inflow particle lifecycle (§4.4).

An inflow particle is created outside a face, touching it (`d_b = -r`); it moves with its fixed
velocity, acts on the fluid but is acted on by nothing (the pair pass skips it), and becomes an
ordinary fluid particle once `d_b > r` for the face it entered through.
"""

from __future__ import annotations

import numpy as np

from ..faces import signed_distances
from ..particles import NO_FACE, Particles


def complete_inflow(p: Particles, box) -> int:
    """Turn pending particles that are fully inside (`d_b > r`) into fluid; returns how many."""
    rows = np.flatnonzero(p.pending)
    if len(rows) == 0:
        return 0
    face = p.inflow_face[rows].astype(np.int64)
    done = rows[signed_distances(p.position[rows], face, box) > p.radius[rows]]
    p.pending[done] = False
    p.inflow_face[done] = NO_FACE
    return len(done)
