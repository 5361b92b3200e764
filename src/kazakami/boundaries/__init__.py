"""Boundary conditions (§4, §5): one module per rule, chosen per face by name in the scene.

A face's `type` ("wall", "outflow", "periodic") and its optional `inflow` ("fixed",
"upwind") each name a rule class below. Adding a rule means adding a module (a `BoundaryRule`
with its `apply` and the hooks of the other stages it acts in), a name in `RULES` and a name in
the scene schema; the force kernels only learn which faces are open, the integrator which
faces take the wall support, and `Simulation` names no rule.
"""

from __future__ import annotations

import numpy as np

from ..faces import FACE_INDEX, FACE_NAMES
from .base import BoundaryRule, StartContext, StepContext, StepEvents
from .fixed_inflow import FixedInflow
from .outflow import Outflow
from .pending import complete_inflow
from .periodic import Periodic
from .upwind_inflow import UpwindInflow
from .wall import WallSafety

RULES: dict[str, type[BoundaryRule]] = {
    "wall": WallSafety,
    "outflow": Outflow,
    "periodic": Periodic,
    "fixed": FixedInflow,
    "upwind": UpwindInflow,
}


def open_faces(scene) -> list[bool]:
    """Per face (x-, x+, y-, y+, z-, z+): open unless it is a wall (§4.5)."""
    return [scene.boundary.faces[f].type != "wall" for f in FACE_NAMES]


def support_faces(rules: list[BoundaryRule]) -> np.ndarray:
    """6 bools: the faces of the rules whose wall support the integrator takes."""
    faces = np.zeros(6, np.bool_)
    for rule in rules:
        if rule.support:
            faces[rule.faces] = True
    return faces


def build_rules(scene, lattice, inflow: bool = True) -> list[BoundaryRule]:
    """The rule objects of a scene, in the order they run each step.

    With `inflow=False` (the settle) inflow rules are left out and periodic faces act as
    outflow faces."""
    faces_by_rule: dict[str, list[int]] = {}
    for name, face in scene.boundary.faces.items():
        kind = face.type if (inflow or face.type != "periodic") else "outflow"
        faces_by_rule.setdefault(kind, []).append(FACE_INDEX[name])
        if inflow and face.inflow is not None:
            faces_by_rule.setdefault(face.inflow, []).append(FACE_INDEX[name])
    rules = [RULES[name](faces, scene, lattice) for name, faces in faces_by_rule.items()]
    return sorted(rules, key=lambda r: r.order)


__all__ = ["RULES", "BoundaryRule", "StartContext", "StepContext", "StepEvents", "build_rules",
           "complete_inflow", "open_faces", "support_faces"]
