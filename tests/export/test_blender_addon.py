"""The Blender add-on (`kazakami blender-addon`, File > Import > kazakami run) installed into
bpy 5.0.1, and `kazakami render --engine cycles` through that Blender: what Blender holds after
an import, and Cycles pictures set against the built-in renderer's."""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

import kazakami
from kazakami import Simulation, load_scene
from kazakami.blender import locate
from kazakami.blender.cycles import render_run_cycles
from kazakami.blender.locate import Blender
from kazakami.cli import main
from kazakami.executor import LocalPool
from kazakami.export import export_run
from kazakami.io.frames import list_frames, read_frame
from kazakami.io.run_reader import read_run
from kazakami.render import render_frame
from kazakami.render.camera import make_camera
from kazakami.render.run import override

HERE = Path(__file__).parent
FPS = 12  # neither Blender's 24 nor kazakami's 30: the import must take the run's


@pytest.fixture(scope="module")
def fire_run(tmp_path_factory) -> Path:
    """A fireball off the box's centre (x = 1.2 of 4: a picture mirrored by mistake shows it on
    the wrong side), 5 frames at 12 fps, exported as VDB and USD into RUN/export."""
    out = tmp_path_factory.mktemp("addon") / "fire"
    scene = load_scene("demo", overrides=[
        "scene.name='fire'", "scene.duration=0.34", f"scene.fps={FPS}", "air.settle='none'",
        "domain.size=[4, 3, 4]", "explosion[0].count=150", "explosion[0].position=[1.2, 1, 2]",
        "explosion[0].radius=0.6", "explosion[0].duration=0.2", "explosion[0].mode='insert'",
    ])
    kazakami.run(Simulation(scene), out, progress=False)
    for fmt in ("vdb", "usd"):
        export_run(out, fmt, progress=False)
    return out


@pytest.fixture(scope="module")
def frames(fire_run) -> dict[int, dict]:
    return {int(p.stem[-6:]): read_frame(p) for p in list_frames(fire_run)}


def _kazakami_to_blender(v) -> np.ndarray:
    """kazakami's (x, y, z), y up, in Blender's z-up world: (x, -z, y)."""
    v = np.asarray(v, float)
    return np.stack([v[..., 0], -v[..., 2], v[..., 1]], axis=-1)


@pytest.fixture(scope="module")
def seen(fire_run, frames, blender_python, tmp_path_factory):
    """What Blender holds after installing the add-on zip and importing the run."""
    work = tmp_path_factory.mktemp("addon-check")
    zip_path = work / "kazakami_run.zip"
    assert main(["blender-addon", "-o", str(zip_path)]) == 0
    bare = work / "bare"
    shutil.copytree(fire_run, bare, ignore=shutil.ignore_patterns("export"))
    with_flames = [n for n, f in frames.items() if np.any(f["kind"] == 1)]
    config = {"zip": str(zip_path), "run": str(fire_run), "bare_run": str(bare),
              "frames": sorted(frames), "points_frame": with_flames[-1],
              "points_png": str(work / "points.png")}
    (work / "config.json").write_text(json.dumps(config))
    # the extension is installed into a user folder of the test's own, not the user's
    env = {**os.environ, "BLENDER_USER_RESOURCES": str(work / "blender-user")}
    done = subprocess.run([str(blender_python), str(HERE / "addon_check.py"),
                           str(work / "config.json"), str(work / "result.json")],
                          capture_output=True, text=True, timeout=600, env=env)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return json.loads((work / "result.json").read_text()), config, zip_path


def test_the_zip_is_an_extension_with_its_manifest_and_framing(seen):
    names = zipfile.ZipFile(seen[2]).namelist()
    assert "blender_manifest.toml" in names and "__init__.py" in names  # at the top
    assert {"vendor/camera.py", "vendor/blender_volume.py"} <= set(names)


def test_the_addon_registers_into_file_import(seen):
    result, _, _ = seen
    assert "bl_ext.user_default.kazakami_run" in result["addons"]
    assert result["operator"]
    assert any(m.endswith("kazakami_run.import_operator") for m in result["menu"])
    assert result["unregistered"]  # and disabling it removes the operator


def test_a_run_without_exports_names_the_export_command(seen):
    result, config, _ = seen
    assert result["bare"] is not None  # the import was refused
    assert f"kazakami export {config['bare_run']} --format vdb" in result["bare"]


def test_the_import_takes_the_runs_frame_range_and_rate(seen, frames):
    result, _, _ = seen
    assert result["status"] == ["FINISHED"]
    scene = result["scene"]
    assert (scene["frame_start"], scene["frame_end"]) == (min(frames), max(frames))
    assert scene["fps"] / scene["fps_base"] == pytest.approx(FPS)
    assert scene["resolution"] == [640, 360]  # the run's [render] width and height
    assert scene["engine"] == "CYCLES" and scene["volume_biased"]  # docs/export.md, Findings
    assert scene["view_transform"] == "Standard"  # the [render] colours as they are


def test_the_volume_has_the_fire_material_and_stands_z_up(seen, frames):
    result, _, _ = seen
    volume = result["volume"]
    assert "BSDF_PRINCIPLED" not in volume["nodes"] and "PRINCIPLED_VOLUME" in volume["nodes"]
    assert volume["density_attribute"] == "density"
    assert volume["temperature_attribute"] == "temperature"
    assert volume["density"] == pytest.approx(2.5 * 2.0)  # [render] extinction x density scale
    assert volume["blackbody"] == pytest.approx(1.0 * 3.0)  # [render] emission x emission scale
    np.testing.assert_allclose(volume["up"], [0, 0, 1], atol=1e-6)
    assert volume["files"] == {str(n): f"fire_{n:04d}.vdb" for n in frames}
    assert result["scene"]["motion_blur"] and volume["velocity_grid"] == "velocity"


def test_the_usd_flames_are_points_at_their_z_up_positions(seen, frames):
    result, config, _ = seen
    frame = frames[config["points_frame"]]
    want = _kazakami_to_blender(frame["position"][frame["kind"] == 1])
    got = np.array(result["points"]["world"])
    assert result["points"]["name"].startswith("flames") and got.shape == want.shape
    np.testing.assert_allclose(np.sort(got, axis=0), np.sort(want, axis=0), atol=1e-4)


def test_the_usd_flames_glow_with_their_temperature(seen):
    _, config, _ = seen
    image = iio.imread(config["points_png"])[..., :3].astype(float)
    hottest = image[_luminance(image) >= np.percentile(_luminance(image), 99)]
    red, blue = hottest[:, 0].mean(), hottest[:, 2].mean()
    assert red > 200 and red > blue + 80  # a hot blackbody: orange-white, not grey


def test_the_camera_is_kazakamis_render_camera(seen, fire_run, frames):
    result, _, _ = seen
    camera = result["camera"]
    assert camera is not None and camera["type"] == "CAMERA"
    settings = read_run(fire_run).settings
    want = make_camera(settings.camera, frames[0]["domain_size"], settings.width,
                       settings.height)
    np.testing.assert_allclose(camera["location"], _kazakami_to_blender(want.eye), atol=1e-4)
    np.testing.assert_allclose(camera["forward"], _kazakami_to_blender(want.forward), atol=1e-5)
    np.testing.assert_allclose(camera["up"], _kazakami_to_blender(want.up), atol=1e-5)
    assert camera["sensor_fit"] == "VERTICAL"
    assert camera["angle_y"] == pytest.approx(math.radians(settings.camera.fov))
    assert camera["determinant"] == pytest.approx(-1.0)  # mirrored: handedness "left"
    assert result["lights"] == ["SUN"]


# ----------------------------------------------------------------------------- Cycles
def _luminance(image) -> np.ndarray:
    return np.asarray(image, float)[..., :3] @ [0.2126, 0.7152, 0.0722]


def _flame_and_background(builtin) -> tuple[np.ndarray, np.ndarray]:
    """Where kazakami's own picture shows fire (well above its backdrop), and where it shows
    only backdrop, two pixels away from any fire."""
    lum = _luminance(builtin)
    flame = lum > np.median(lum) + 60
    near = flame.copy()
    for axis in (0, 1):
        for shift in (-2, -1, 1, 2):
            near |= np.roll(flame, shift, axis=axis)
    return flame, ~near


def _builtin(run, frame, width=160, height=90):
    settings = override(read_run(run).settings, width=width, height=height)
    return render_frame(frame, settings, frame["domain_size"])


@pytest.fixture(scope="module")
def cycles_run(fire_run, blender_python, tmp_path_factory):
    """A copy of the run without its exports, rendered by the command of the docs."""
    run = tmp_path_factory.mktemp("cycles") / "fire"
    shutil.copytree(fire_run, run, ignore=shutil.ignore_patterns("export"))
    done = subprocess.run(
        [sys.executable, "-m", "kazakami.cli", "render", str(run), "--engine", "cycles",
         "--frames", "0:2", "--width", "160", "--height", "90", "--samples", "8",
         "--blender", str(blender_python)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return run, done


def test_cycles_writes_two_pngs_and_a_movie_with_a_progress_bar(cycles_run):
    run, done = cycles_run
    pngs = sorted((run / "render").glob("*.png"))
    assert [p.name for p in pngs] == ["frame_000000.png", "frame_000001.png"]
    assert sorted(p.name for p in (run / "export").iterdir()) == ["fire_0000.vdb",
                                                                  "fire_0001.vdb"]
    assert not list((run / "render").glob(".*")) and not list((run / "render").glob("*tmp*"))
    movie = list(iio.imiter(run / "movie.mp4"))
    assert len(movie) == 2 and movie[1].shape == (90, 160, 3)
    assert np.abs(movie[1].astype(int) - iio.imread(pngs[1])[..., :3].astype(int)).mean() < 8
    assert "cycles fire" in done.stderr and "2/2" in done.stderr


def test_cycles_fire_is_where_the_builtin_renderer_shows_it(cycles_run, frames):
    run, _ = cycles_run
    builtin = _builtin(run, frames[1])
    flame, background = _flame_and_background(builtin)
    assert flame.sum() > 30  # frame 1 holds a fireball in the built-in picture
    cycles = _luminance(iio.imread(run / "render" / "frame_000001.png"))
    assert cycles[flame].mean() > cycles[background].mean() + 40
    # the left-right mirror is kazakami's: on the wrong side the fire would miss its pixels
    mirrored = cycles[:, ::-1]
    assert cycles[flame].mean() > mirrored[flame].mean() + 20


def test_cycles_shows_no_fire_where_the_run_has_none(cycles_run, frames):
    run, _ = cycles_run
    assert not np.any(frames[0]["kind"] == 1)  # frame 0: the state before the first flame
    flame, _ = _flame_and_background(_builtin(run, frames[1]))
    before = _luminance(iio.imread(run / "render" / "frame_000000.png"))
    fire = _luminance(iio.imread(run / "render" / "frame_000001.png"))
    assert before[flame].mean() < fire[flame].mean() - 40


def test_cycles_frames_as_tasks_of_an_executor_with_an_export_with_gaps(fire_run, frames,
                                                                        blender_python,
                                                                        tmp_path):
    run = tmp_path / "fire"
    shutil.copytree(fire_run, run, ignore=shutil.ignore_patterns("export"))
    pngs = render_run_cycles(run, Blender(Path(blender_python), True), frames="2,4",
                             width=96, height=54, samples=2, movie=False, progress=False,
                             executor=LocalPool(2))
    assert [p.name for p in pngs] == ["frame_000002.png", "frame_000004.png"]
    assert sorted(p.name for p in (run / "export").iterdir()) == ["fire_0002.vdb",
                                                                  "fire_0004.vdb"]
    assert not (run / "render" / ".blender-addon").exists()  # the workers' copy is removed
    pictures = [_luminance(iio.imread(p)) for p in pngs]
    assert pictures[0].shape == (54, 96)
    for number, picture in zip((2, 4), pictures):  # each frame shows its own file's fire
        flame, background = _flame_and_background(_builtin(run, frames[number], 96, 54))
        assert picture[flame].mean() > picture[background].mean() + 20
    assert np.abs(pictures[0] - pictures[1]).mean() > 1  # not one file shown twice


def test_the_blender_venv_of_the_current_folder_is_found(blender_python, monkeypatch):
    if blender_python.parent.parent.name != ".venv-blender":
        pytest.skip("KAZAKAMI_BLENDER_PYTHON names another Python")
    monkeypatch.delenv(locate.ENV, raising=False)
    monkeypatch.setenv("PATH", "/nonexistent")  # no blender on PATH
    monkeypatch.chdir(blender_python.parents[2])
    assert locate.find_blender() == Blender(Path.cwd() / locate.VENV_PYTHON, True)


# ----------------------------------------------------------------------------- errors
def test_without_a_blender_one_line_says_how_to_get_one(fire_run, tmp_path, monkeypatch,
                                                        capsys):
    monkeypatch.delenv(locate.ENV, raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))  # no blender on it
    monkeypatch.chdir(tmp_path)  # no .venv-blender here
    monkeypatch.setattr(locate, "CHECKOUT", tmp_path)  # nor in the checkout
    assert main(["render", str(fire_run), "--engine", "cycles", "-q"]) == 1
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("kazakami: error: no Blender found")
    assert "--blender" in lines[0] and "pip install bpy" in lines[0]


@pytest.mark.parametrize(("args", "names"), [
    (["--engine", "cycles", "--blender", "/no/such/blender"], "--blender /no/such/blender"),
    (["--engine", "cycles", "--exposure", "2"], "--exposure"),
    (["--engine", "cycles", "--skip-existing"], "--skip-existing"),
    (["--engine", "cycles", "--samples", "0"], "--samples"),
    (["--engine", "eevee"], "--engine"),
    (["--samples", "8"], "--samples"),
])
def test_bad_engine_flags_exit_2_naming_the_flag(fire_run, capsys, args, names):
    assert main(["render", str(fire_run), "-q", *args]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("kazakami: error: ") and names in lines[0]


def test_the_environment_variable_names_the_blender(tmp_path, monkeypatch):
    python = tmp_path / "python3.11"
    python.write_text("")
    monkeypatch.setenv(locate.ENV, str(python))
    assert locate.find_blender() == Blender(python, True)
    assert locate.find_blender("/bin/sh").is_python is False  # a program, run as blender
    assert Blender(Path("/opt/blender"), False).command(Path("s.py"), "c.json") == [
        "/opt/blender", "--background", "--factory-startup", "--python", "s.py", "--",
        "c.json"]


def test_blender_addon_wants_a_zip_name(tmp_path, capsys):
    assert main(["blender-addon", "-o", str(tmp_path / "addon.txt")]) == 2
    assert "-o" in capsys.readouterr().err
