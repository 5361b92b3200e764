"""Every bad input is one line and exit 2 naming the key or flag; the schema catches what the
code would reject later; size guards refuse what cannot fit; no command shows a traceback."""

import pytest
from robustness_helpers import TINY, kazakami, snapshot, tiny_scene

from kazakami import size_guard
from kazakami.cli import main
from kazakami.scene import SceneError, load_scene


def _one_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert err.startswith("kazakami: error: ") and len(err.splitlines()) == 1, err
    assert "Traceback" not in err
    return err


@pytest.mark.parametrize("override, key", [
    ("model.c_int=inf", "model.c_int"),
    ("model.c_vis=nan", "model.c_vis"),
    ("domain.size=[nan, 3.0, 3.0]", "domain.size"),
    ("explosion[0].radius=inf", "explosion[0].radius"),
    ("explosion[0].velocity=[1.0, -inf, 0.0]", "explosion[0].velocity"),
    ("render.camera.fov=nan", "render.camera.fov"),
    ("scene.seed=-5", "scene.seed"),
    ("air.spacing_factor=0.7", "air.spacing_factor"),
    ("explosion[0].count=true", "explosion[0].count"),
    ("output.checkpoint_every=false", "output.checkpoint_every"),
    ("scene.duration='2'", "scene.duration"),
    ("explosion[0].radius=50", "explosion[0].radius"),
    ("air.mass=1e-320", "air.mass"),
    ("explosion[0].count=99999999999999999999", "explosion[0].count"),
    ("scene.duration.x=1", "scene.duration is a value"),
    ("explosion.count=5", "explosion is a list"),
    ("scene[0]=1", "scene is not a list"),
    ("explosion[3].count=5", "no entry [3]"),
    ("explosion[0].drive=nozzle", "explosion[0].drive"),
    ("model.t_max=hottest", "model.t_max"),
])
def test_a_bad_set_names_the_flag_and_the_key(tmp_path, capsys, override, key):
    out = tmp_path / "out"
    assert main(["run", str(tiny_scene(tmp_path)), "-o", str(out), "--set", override]) == 2
    err = _one_error(capsys)
    assert f"--set {override.split('=')[0]}" in err and key in err
    assert not out.exists()


@pytest.mark.parametrize("old, new, key", [
    ("count = 100", "count = 100\ntemperature = inf", "explosion[0].temperature"),
    ("radius = 0.5", "radius = nan", "explosion[0].radius"),
    ('name = "tiny"', "seed = true", "scene.seed"),
    ('settle = "none"', 'settle = "none"\nspacing_factor = 0.5', "air.spacing_factor"),
    ("size = [3.0, 3.0, 3.0]", "size = [3.0, inf, 3.0]", "domain.size"),
])
def test_a_bad_value_in_a_file_names_the_key(tmp_path, old, new, key):
    with pytest.raises(SceneError) as exc:
        load_scene(tiny_scene(tmp_path, TINY.replace(old, new)))
    assert any(p.startswith(key) for p in exc.value.problems), exc.value.problems


def test_a_resolution_that_underflows_is_refused(capsys):
    assert main(["info", "demo", "--resolution", "1e-300"]) == 2
    assert "--resolution" in _one_error(capsys)
    assert main(["info", "demo", "--resolution", "nan"]) == 2
    assert "argument --resolution" in _one_error(capsys)


@pytest.mark.parametrize("content, what", [
    (b"\x00\x01\x02binary\xff", "binary file"),
    ("[scene]\nname = 'caf\u00e9'\n".encode("latin-1"), "not UTF-8"),
])
def test_a_binary_or_non_utf8_scene_file_is_bad_input(tmp_path, capsys, content, what):
    scene = tmp_path / "scene.toml"
    scene.write_bytes(content)
    for command in ("info", "run"):
        assert main([command, str(scene)]) == 2
        assert what in _one_error(capsys)


def test_the_users_scene_file_is_never_overwritten(tmp_path, capsys):
    project = tmp_path / "p"
    project.mkdir()
    scene = project / "scene.toml"
    scene.write_text("# my comments\n" + TINY)
    for extra in ([], ["--force"]):
        assert main(["run", str(scene), "-o", str(project), "-q", *extra]) == 2
        assert "scene file it runs" in _one_error(capsys)
    assert main(["run", str(tiny_scene(tmp_path)), "-o", str(project), "-q"]) == 2  # another
    assert "a scene.toml that a run would overwrite" in _one_error(capsys)
    assert scene.read_text().startswith("# my comments") and not (project / "frames").exists()


def test_a_scene_too_big_for_memory_or_disk_is_refused_with_the_override(tmp_path, capsys,
                                                                         monkeypatch):
    out = tmp_path / "big"
    assert main(["run", str(tiny_scene(tmp_path)), "-o", str(out),
                 "--set", "domain.size=[2000.0, 200.0, 200.0]"]) == 2
    err = _one_error(capsys)
    assert "GiB of memory" in err and "--no-size-check" in err and not out.exists()
    monkeypatch.setattr(size_guard, "free_disk", lambda folder: 1000)
    assert main(["run", str(tiny_scene(tmp_path)), "-o", str(out), "-q"]) == 2
    assert "of disk" in _one_error(capsys) and not out.exists()
    assert main(["run", str(tiny_scene(tmp_path)), "-o", str(out), "-q", "--no-size-check"]) == 0


@pytest.mark.parametrize("args, flag", [
    (["render", "{run}", "--camera", "1,nan,1"], "--camera"),
    (["render", "{run}", "--fps", "inf"], "--fps"),
    (["render", "{run}", "--width", "100000"], "--width"),
    (["sheet", "{run}", "--frames", "0", "--tile-width", "100000"], "--tile-width"),
    (["compare", "{run}", "{run}", "--voxel", "1e-4", "-o", "{tmp}/cmp"], "--voxel"),
    (["run", "demo", "--duration", "nan"], "--duration"),
    (["experiment", "fig8", "--jobs", "0"], "--jobs"),
    (["info", "{tmp}"], "is a folder"),
    (["run", "--resume", "{run}", "--set", "scene.fps=2"], "--resume"),
])
def test_commands_answer_bad_flags_in_one_line(finished_run, tmp_path, capsys, args, flag):
    before = snapshot(finished_run)
    argv = [a.format(run=finished_run, tmp=tmp_path) for a in args]
    assert main(argv) == 2
    assert flag in _one_error(capsys)
    assert snapshot(finished_run) == before
    assert not (tmp_path / "cmp").exists()


def test_an_io_error_is_one_line_naming_the_path(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    assert main(["run", str(tiny_scene(tmp_path)), "-o", str(blocker / "out"), "-q"]) == 1
    assert str(blocker) in _one_error(capsys)


def test_experiment_whose_run_blows_up_fails_in_one_line(tmp_path):
    # a stiff model under steps far past its limits: some runs blow up within a few steps
    code, err = kazakami("experiment", "fig8", "-o", tmp_path / "exp", "--resolution", "0.1",
                         "--duration", "0.2", "--set", "model.c_int=1e9",
                         *[a for k in ("dt_max=1", "c_stiff=20", "cfl=20", "c_acc=20")
                           for a in ("--set", f"time.{k}")],
                         "--set", "air.settle=none", "--set", "air.jitter=0", "--no-sheets", "-q")
    assert code == 1 and "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert last.startswith("kazakami: error: ") and "runs failed" in last
    assert "unstable at step" in last
