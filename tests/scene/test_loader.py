"""Scene files (SPEC §7): defaults, overrides, built-ins, and one clear message per problem."""

import tomllib

import pytest

from kazakami.cli import main
from kazakami.scene import SceneError, builtin_names, load_scene, validate_scene

BASE = 'schema_version = 1\n[domain]\nsize = [4.0, 3.0, 4.0]\n'


def _problems(tmp_path, text, *sets):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(SceneError) as exc:
        load_scene(f, overrides=list(sets))
    return exc.value.problems


def test_defaults_are_the_papers():
    s = validate_scene({"domain": {"size": [4, 3, 4]}})
    m = s.model
    assert (m.c_vis, m.c_int, m.c_buo, m.c_con, m.c_rad, m.k) == (
        0.1, 15.0, 0.5, 0.5, 1000.0, 0.003
    )
    assert (s.air.mass, s.air.temperature, s.air.spacing_factor) == (0.025, 288.0, 0.8)
    assert s.boundary.faces["y-"].type == "wall"
    assert {f: r.inflow for f, r in s.boundary.faces.items() if f != "y-"} == dict.fromkeys(
        ["x-", "x+", "y+", "z-", "z+"], "upwind")


@pytest.mark.parametrize("text, sets, expected", [
    (BASE + "[air]\nmas = 1\n", [], "air.mas: unknown key; valid keys: mass"),
    (BASE + "[air]\nmass = 'heavy'\n", [], "air.mass: "),
    (BASE + "[air]\nmass = -1.0\n", [], "air.mass: input should be greater than 0"),
    (BASE + "[scene]\nfps = 0\n", [], "scene.fps: input should be greater than 0"),
    (BASE + "[scene]\nduration = -2\n", [], "scene.duration: input should be greater than 0"),
    ("[domain]\nsize = [4.0, -3.0, 4.0]\n", [],
     "domain: size: every length must be > 0, got y = -3.0"),
    (BASE + "[[explosion]]\nposition = [1, 1, 1]\n[[explosion]]\nposition = [1, 1]\n", [],
     "explosion[1].position: expected 3 numbers, got 2"),
    (BASE + "[[explosion]]\nposition = [1, 9, 1]\n", [],
     "explosion[0].position: y = 9.0 is outside the domain"),
    (BASE + '[boundary]\n"x-" = "periodic"\n', [], "face 'x-' is periodic but its partner 'x+'"),
    (BASE + '[boundary]\n"w+" = "wall"\n', [],
     "boundary.w+: unknown key; valid keys: setting, x-, x+"),
    (BASE + '[boundary]\n"x-" = "door"\n', [], "boundary.x-: expected \"wall\", \"outflow\""),
    (BASE + "[model]\nweight = 'cubic'\n", [], "model.weight: expected one of 'linear' or 'mps'"),
    (BASE, ["scene.nope=1"], "scene.nope: unknown key"),
    (BASE + "[air\n", [], "TOML syntax error"),
])
def test_bad_input_names_the_key(tmp_path, text, sets, expected):
    problems = _problems(tmp_path, text, *sets)
    assert any(expected in p for p in problems), problems


def test_every_problem_is_reported(tmp_path):
    problems = _problems(tmp_path, BASE + "[air]\nmass = 0\nvelocity = [1]\n[model]\nc_int = -1\n")
    assert len(problems) == 3


def test_syntax_error_gives_line(tmp_path):
    problems = _problems(tmp_path, BASE + "\n\n[air]\nmass = = 2\n")
    assert "line 7" in problems[0]


def test_missing_file_and_unknown_name(tmp_path):
    with pytest.raises(SceneError, match="no such scene file"):
        load_scene(tmp_path / "nope.toml")
    with pytest.raises(SceneError, match="built-in scenes: demo"):
        load_scene("no-such-scene")


@pytest.mark.parametrize("args", [
    ["info", "nosuchfile.toml"], ["info", "demo", "--set", "air.mass=-1"],
    ["run", "demo", "--set", "scene.fps=0"], ["run"], ["info", "demo", "--set", "novalue"],
    ["run", "demo", "--bogus-flag"],
])
def test_cli_bad_input_exits_2_and_writes_nothing(tmp_path, args, capsys):
    out = tmp_path / "out"
    assert main(args + ["-o", str(out)] if args[0] == "run" and len(args) > 1 else args) == 2
    assert not out.exists()
    assert "error" in capsys.readouterr().err


def test_overrides_and_list_entries():
    s = load_scene("fig9a", overrides=["scene.duration=2", "explosion[0].count=10",
                                       'boundary.upwind.variant="paper"', "air.settle=none"])
    assert s.scene.duration == 2.0 and s.explosion[0].count == 10
    assert s.boundary.upwind.variant == "paper" and s.air.settle == "none"
    s = load_scene("fig9a", overrides={"explosion.0.radius": 0.5})
    assert s.explosion[0].radius == 0.5


@pytest.mark.parametrize("name", builtin_names())
def test_builtins_load_and_round_trip(name, tmp_path):
    import tomli_w

    s = load_scene(name)
    f = tmp_path / "resolved.toml"
    f.write_text(tomli_w.dumps(s.to_toml_dict()))
    again = load_scene(f)
    assert again.to_toml_dict() == s.to_toml_dict()
    assert again.boundary.faces == s.boundary.faces
    assert tomllib.loads(f.read_text())["air"]["mass"] == 0.025  # defaults filled in


def test_upwind_exclusion_default_follows_the_variant():
    def factor(**upwind):
        return validate_scene({"domain": {"size": [4, 3, 4]},
                               "boundary": {"upwind": upwind}}).boundary.upwind.exclusion_factor
    assert factor() == 0.95 and factor(variant="paper") == 1.0
    assert factor(variant="paper", exclusion=0.9) == 0.9
