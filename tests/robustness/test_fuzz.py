"""Property-based tests: random scene documents, TOML texts and `--set` overrides never give a
traceback, and `kazakami info` answers each with exit status 0 or 2 (no simulation runs)."""

import contextlib

import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kazakami.cli import main
from kazakami.scene import SceneError, load_scene, validate_scene
from kazakami.scene.schema import Scene

FUZZ = settings(max_examples=60, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

# the keys of the schema, and values of every TOML type around their valid ranges
KEYS = {table: list(model.model_fields) for table, model in (
    ("scene", Scene.model_fields["scene"].annotation),
    ("air", Scene.model_fields["air"].annotation),
    ("model", Scene.model_fields["model"].annotation),
    ("time", Scene.model_fields["time"].annotation),
    ("output", Scene.model_fields["output"].annotation))}
numbers = st.one_of(st.integers(-10**30, 10**30), st.floats(allow_nan=True, allow_infinity=True),
                    st.sampled_from([0, 1, -1, 0.5, 1e-300, 1e300, 2**63]))
scalars = st.one_of(numbers, st.booleans(), st.text(max_size=8),
                    st.sampled_from(["fire", "none", "fcc", "upwind", "wall", "outflow"]))
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=6), inner, max_size=3)),
    max_leaves=8)


@st.composite
def documents(draw):
    doc = {"domain": {"size": draw(st.one_of(
        st.lists(st.floats(0.5, 6.0), min_size=3, max_size=3), values))}}
    for table, keys in KEYS.items():
        chosen = draw(st.lists(st.sampled_from(keys), max_size=3, unique=True))
        if chosen:
            doc[table] = {k: draw(values) for k in chosen}
    if draw(st.booleans()):
        doc["explosion"] = [{"position": draw(st.one_of(
            st.lists(st.floats(-1.0, 7.0), min_size=3, max_size=3), values)),
            "radius": draw(numbers), "count": draw(numbers)}]
    if draw(st.booleans()):
        doc[draw(st.text(max_size=6))] = draw(values)
    return doc


@FUZZ
@given(documents())
def test_random_documents_validate_or_raise_scene_error(doc):
    try:
        validate_scene(doc)
    except SceneError as exc:
        assert exc.problems and all(isinstance(p, str) and p for p in exc.problems)


@FUZZ
@given(st.one_of(st.text(max_size=200), st.binary(max_size=200).map(
    lambda b: b.decode("latin-1"))))
def test_random_toml_text_loads_or_raises_scene_error(tmp_path_factory, text):
    path = tmp_path_factory.getbasetemp() / "fuzz.toml"
    path.write_text(text, encoding="utf-8", errors="surrogateescape")
    with contextlib.suppress(SceneError):  # anything else fails the test
        load_scene(path)


def _toml_value(value) -> str:
    try:
        return tomli_w.dumps({"v": value})[4:].strip()
    except (TypeError, ValueError):
        return str(value)


@FUZZ
@given(st.lists(st.sampled_from([f"{t}.{k}" for t, ks in KEYS.items() for k in ks]
                                + ["explosion[0].count", "explosion[0].radius", "domain.size",
                                   "explosion.count", "scene.duration.x", "render.width",
                                   "boundary.x-", "x[1]", ""]), min_size=1, max_size=3),
       st.lists(st.one_of(values.map(_toml_value), st.text(max_size=10)), min_size=3,
                max_size=3))
def test_random_set_overrides_exit_0_or_2(capsys, keys, texts):
    argv = ["info", "demo", "--set", "air.settle=none"]
    for key, text in zip(keys, texts):
        argv += ["--set", f"{key}={text}"]
    status = main(argv)
    captured = capsys.readouterr()
    assert status in (0, 2), captured.err
    assert "Traceback" not in captured.err
    if status == 2:
        assert all(line.startswith("kazakami: error: ")
                   for line in captured.err.strip().splitlines())

