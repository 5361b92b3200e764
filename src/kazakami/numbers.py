"""Numbers in scene files and render settings: finite, and never a boolean or a string.

pydantic by itself takes `true` for a count (as 1) and `"1.5"` for a length; NaN and infinity
pass every bound. `STRICT_NUMBERS` (model config) and `check_number` (a before-validator for
every field) close those doors for every numeric key, including keys added later.
"""

from __future__ import annotations

import types
import typing

STRICT_NUMBERS = {"allow_inf_nan": False}
INT_LIMIT = 2**63  # what numpy and numba take as an integer


def _numeric(annotation) -> bool:
    """Whether a field annotation is a number (int or float, possibly Annotated or optional)."""
    if annotation in (int, float):
        return True
    if typing.get_origin(annotation) is typing.Annotated:
        return _numeric(typing.get_args(annotation)[0])
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        return bool(args) and all(_numeric(a) for a in args)
    return False


def check_number(cls, value, info):
    """Refuse a boolean or a string where a number is meant, and integers past `INT_LIMIT`."""
    field = cls.model_fields.get(info.field_name)
    if field is None or not _numeric(field.annotation):
        return value
    if isinstance(value, (bool, str)):
        raise ValueError(f"expected a number, got {type(value).__name__} {value!r}")
    if isinstance(value, int) and abs(value) >= INT_LIMIT:
        raise ValueError(f"{value} is too large (at most {INT_LIMIT - 1})")
    return value
