"""Scene files: schema, loading, overrides and the built-in scenes (SPEC §7)."""

from .errors import SceneError
from .loader import (
    apply_overrides,
    builtin_names,
    load_scene,
    parse_override,
    validate_scene,
)
from .schema import FACE_NAMES, PARTNER, SCHEMA_VERSION, Scene

__all__ = [
    "FACE_NAMES", "PARTNER", "SCHEMA_VERSION", "Scene", "SceneError", "apply_overrides",
    "builtin_names", "load_scene", "parse_override", "validate_scene",
]
