"""Reading scene files: TOML in, a validated `Scene` out, or one clear message per problem."""

from __future__ import annotations

import re
import tomllib
from collections.abc import Iterable, Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import pydantic

from .errors import SceneError
from .paper import SETTING_NAMES, apply_paper_rules
from .resolution import at_resolution
from .schema import Scene

BUILTIN_PACKAGE = "kazakami.scene.builtin"


# ----------------------------------------------------------------------------- built-ins
def builtin_names() -> list[str]:
    """Names of the scenes shipped with kazakami."""
    files = resources.files(BUILTIN_PACKAGE).iterdir()
    return sorted(f.name[:-5] for f in files if f.name.endswith(".toml"))


def _builtin_text(name: str) -> str | None:
    f = resources.files(BUILTIN_PACKAGE) / f"{name}.toml"
    return f.read_text() if f.is_file() else None


def _resolve_source(path_or_name: str | Path) -> tuple[dict, str]:
    """Raw TOML dict and a label for messages; `NAME-SETTING` is the paper's run (`paper.py`)."""
    label = str(path_or_name)
    p = Path(path_or_name)
    if p.is_file() or p.suffix == ".toml" or "/" in label:
        if p.is_dir():
            raise SceneError([f"{p} is a folder, not a scene file (.toml)"], label)
        if not p.is_file():
            raise SceneError([f"no such scene file: {p}"], label)
        return _parse(_read_text(p, label), label), label
    text = _builtin_text(label)
    setting = None
    if text is None and "-" in label:
        base, _, setting = label.rpartition("-")
        if setting in SETTING_NAMES:
            text = _builtin_text(base)
    if text is None and p.is_dir():
        raise SceneError([f"{p} is a folder, not a scene file (.toml)"], label)
    if text is None:
        raise SceneError(
            [f"no scene file or built-in scene named {label!r}; built-in scenes: "
             + ", ".join(builtin_names()) + " (each also as the paper's runs NAME-inflow, "
             "NAME-periodic, NAME-upwind)"],
            label,
        )
    raw = _parse(text, f"built-in scene {label}")
    if setting is not None:
        apply_paper_rules(raw, setting)
        raw.setdefault("scene", {})["name"] = label
    return raw, f"built-in scene {label}"


def _read_text(path: Path, label: str) -> str:
    """The file's text; a binary or non-UTF-8 file is a `SceneError` (OSError passes)."""
    data = path.read_bytes()
    if b"\0" in data:
        raise SceneError([f"{path} is a binary file, not a scene file (TOML text)"], label)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SceneError([f"{path} is not UTF-8 text (byte {exc.start}); a scene file is TOML "
                          "in UTF-8"], label) from None


def _parse(text: str, label: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError([f"TOML syntax error: {exc}"], label) from None


# ----------------------------------------------------------------------------- overrides
_INDEX = re.compile(r"^([A-Za-z_][\w-]*)\[(\d+)\]$")


def parse_override(text: str) -> tuple[list[str | int], Any]:
    """`section.key=value` (value in TOML syntax, bare words as strings) -> (path, value).

    List entries are addressed as `explosion[0].count=100` or `explosion.0.count=100`.
    """
    if "=" not in text:
        raise SceneError([f"--set {text!r}: expected section.key=value"], "command line")
    key, _, value = text.partition("=")
    path: list[str | int] = []
    for part in key.strip().split("."):
        m = _INDEX.match(part)
        if m:
            path += [m.group(1), int(m.group(2))]
        elif part.isdigit():
            path.append(int(part))
        elif part:
            path.append(part.strip('"'))
        else:
            raise SceneError([f"--set {text!r}: empty key in {key!r}"], "command line")
    try:
        parsed = tomllib.loads(f"v = {value.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value.strip()
    return path, parsed


def apply_overrides(raw: dict, overrides: Iterable[str] | Mapping[str, Any]) -> dict:
    """Set each override into the raw scene dict (in place) and return it."""
    if isinstance(overrides, Mapping):
        items = [([*_split(k)], v) for k, v in overrides.items()]
    else:
        items = [parse_override(o) for o in overrides]
    for path, value in items:
        node: Any = raw
        for i, part in enumerate(path):
            _check_step(node, part, path, i)
            if i == len(path) - 1:
                node[part] = value
            elif isinstance(part, int):
                node = node[part]
            else:
                node = node.setdefault(part, [] if isinstance(path[i + 1], int) else {})
    return raw


def _check_step(node, part, path, i) -> None:
    """Refuse an override path that indexes a table by number, a list by name, or steps into a
    value that is neither."""
    where = _dotted(path[:i]) or "the scene"
    if isinstance(part, int):
        if not isinstance(node, list):
            raise SceneError([f"--set {_dotted(path)}: {where} is not a list, so it has no "
                              f"entry [{part}]"], "command line")
        if part >= len(node):
            raise SceneError([f"--set {_dotted(path)}: no entry [{part}] in {where} (there are "
                              f"{len(node)})"], "command line")
    elif isinstance(node, list):
        raise SceneError([f"--set {_dotted(path)}: {where} is a list: address an entry as "
                          f"{where}[0].{part}"], "command line")
    elif not isinstance(node, dict):
        raise SceneError([f"--set {_dotted(path)}: {where} is a value ({node!r}), not a table "
                          "with keys"], "command line")


def _split(key: str) -> list[str | int]:
    return parse_override(f"{key}=0")[0]


def _dotted(path) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (("." if out else "") + str(p))
    return out


# ----------------------------------------------------------------------------- validation
def _format_error(err: dict) -> str:
    loc = _dotted(err["loc"])
    kind = err["type"]
    ctx = err.get("ctx") or {}
    if kind == "extra_forbidden":
        return f"{loc}: unknown key"
    if kind == "missing":
        return f"{loc}: required key is missing"
    if kind == "literal_error":
        return f"{loc}: expected one of {ctx.get('expected')}, got {err.get('input')!r}"
    if kind == "value_error":
        msg = str(ctx.get("error", err["msg"]))
        return f"{loc}: {msg}" if loc else msg
    if kind in ("greater_than", "greater_than_equal", "less_than"):
        return f"{loc}: {err['msg'].lower()}, got {err.get('input')!r}"
    return f"{loc}: {err['msg'].lower()}, got {err.get('input')!r}"


def _known_keys(model: type[pydantic.BaseModel]) -> list[str]:
    return [f.alias or name for name, f in model.model_fields.items()]


def _unknown_key_hint(raw: dict, loc: tuple) -> str:
    """The valid keys at the place an unknown key was found."""
    model: Any = Scene
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        field = next((f for n, f in model.model_fields.items() if (f.alias or n) == part), None)
        if field is None:
            return ""
        ann = field.annotation
        sub = getattr(ann, "__args__", None)
        candidates = [ann, *(sub or [])]
        model = next(
            (c for c in candidates if isinstance(c, type) and issubclass(c, pydantic.BaseModel)),
            None,
        )
        if model is None:
            return ""
    return "; valid keys: " + ", ".join(_known_keys(model))


def validate_scene(raw: dict, label: str = "scene",
                   blame: Mapping[tuple, str] | None = None) -> Scene:
    """Validate a raw TOML dict into a `Scene` or raise `SceneError` listing every problem.
    `blame` maps key paths to the flag that set them (`--set k=v`), which then leads the
    problem's message."""
    try:
        return Scene.model_validate(raw)
    except pydantic.ValidationError as exc:
        problems = []
        for err in exc.errors():
            err = dict(err)
            err["loc"] = tuple(p for p in err["loc"] if not str(p).startswith("function-"))
            msg = _format_error(err)
            if err["type"] == "extra_forbidden":
                msg += _unknown_key_hint(raw, err["loc"])
            flag = _flag_for(err["loc"] or _leading_key(msg), blame or {})
            problems.append(f"{flag}: {msg}" if flag else msg)
        raise SceneError(problems, label) from None


def _flag_for(loc: tuple, blame: Mapping[tuple, str]) -> str | None:
    """The flag that set the key at `loc` or a table above it (the longest match), else one
    that set a key inside the table at `loc` (a check of the whole table failed)."""
    for n in range(len(loc), 0, -1):
        if loc[:n] in blame:
            return blame[loc[:n]]
    inside = [flag for path, flag in blame.items() if loc and path[:len(loc)] == loc]
    return inside[0] if inside else None


def _leading_key(msg: str) -> tuple:
    """The key path a whole-scene check's message starts with (`explosion[0].radius: ...`)."""
    key = msg.partition(":")[0]
    try:
        return tuple(_split(key)) if re.fullmatch(r"[\w\[\].-]+", key) else ()
    except SceneError:
        return ()


def _coarsened(scene: Scene, resolution, label: str) -> Scene:
    """`at_resolution`, with what it makes of the scene validated again: a tiny factor makes
    masses and `c_int` overflow."""
    why = "the numbers overflow"
    try:
        coarse = at_resolution(scene, resolution)
        if coarse is not scene:
            Scene.model_validate(coarse.model_dump())
        return coarse
    except OverflowError:
        pass
    except pydantic.ValidationError as exc:
        why = _format_error(dict(exc.errors()[0]))
    raise SceneError([f"--resolution: {resolution!r} is too small ({why}); valid: 0 < F <= 1, "
                      "e.g. 0.1"], label)


def load_scene(path_or_name: str | Path, overrides: Iterable[str] | Mapping[str, Any] = (),
               resolution: float = 1.0) -> Scene:
    """Load a scene from a TOML path or a built-in name, apply `--set` style overrides, validate,
    and coarsen it by `resolution` (`kazakami.scene.resolution`; 1 leaves it as it is).

    >>> scene = load_scene("demo", overrides=["scene.duration=1.0"])
    """
    raw, label = _resolve_source(path_or_name)
    apply_overrides(raw, overrides)
    blame = {} if isinstance(overrides, Mapping) else {
        tuple(parse_override(o)[0]): f"--set {o}" for o in overrides}
    return _coarsened(validate_scene(raw, label, blame), resolution, label)
