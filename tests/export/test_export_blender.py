"""Blender (pip `bpy` 5.0.1 in its own venv) imports the USD points, the VDB sequence and the
PLY, and renders a VDB frame with Cycles: one Blender process does it all (blender_check.py)."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

import kazakami.export
from kazakami.io.frames import list_frames, read_frame

HERE = Path(__file__).parent


@pytest.fixture(scope="module")
def blender(run_dir, exported, blender_python, tmp_path_factory):
    """What Blender saw, and the frames it should have seen."""
    frames = {int(p.stem[-6:]): read_frame(p) for p in list_frames(run_dir)}
    with_flames = [n for n, f in frames.items() if np.any(f["kind"] == 1)]
    work = tmp_path_factory.mktemp("blender")
    config = {
        "usd": str(exported["usd"][0]), "vdb": str(exported["vdb"][0]),
        "ply": str(exported["ply"][with_flames[-1]]), "frames": sorted(frames),
        "render_frame": with_flames[0], "png": str(work / "fire.png"),
        "recipe_dir": str(Path(kazakami.export.__file__).parent),
    }
    (work / "config.json").write_text(json.dumps(config))
    done = subprocess.run([str(blender_python), str(HERE / "blender_check.py"),
                           str(work / "config.json"), str(work / "result.json")],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return json.loads((work / "result.json").read_text()), frames, config


def _rows(frame, kind):
    keep = (frame["kind"] == kind) & ~frame["pending"]
    return {k: frame[k][keep] for k in ("position", "radius", "velocity", "temperature", "kind",
                                        "id")}


def test_blender_imports_the_usd_points_of_every_frame(blender):
    seen, frames, _ = blender
    usd = seen["usd"]
    assert usd["objects"] == ["air", "flames"]
    # a stage in metres is imported at scale 1 (without metersPerUnit, Blender scales by 0.01)
    assert usd["scale"] == {"air": pytest.approx([1, 1, 1]), "flames": pytest.approx([1, 1, 1])}
    assert (usd["frame_start"], usd["frame_end"]) == (min(frames), max(frames))
    held = None
    for number, frame in sorted(frames.items()):
        for name, kind in (("flames", 1), ("air", 0)):
            if kind == 0:  # between the frames that hold the air, USD holds its last sample
                held = frame if not frame["flames_only"] else held
                frame = held
            want = _rows(frame, kind)
            got = usd["frames"][name][str(number)]
            assert got["count"] == len(want["id"])
            if not got["count"]:
                continue
            np.testing.assert_allclose(got["position"], want["position"], rtol=1e-6)
            np.testing.assert_allclose(got["radius"], want["radius"], rtol=1e-6)
            np.testing.assert_allclose(got["velocity"], want["velocity"], rtol=1e-6)
            np.testing.assert_allclose(got["temperature"], want["temperature"], rtol=1e-6)
            np.testing.assert_array_equal(got["kind"], want["kind"])
            assert "id" not in got  # Blender 5.0.1 drops the points' ids (docs/export.md)


def test_blender_imports_the_vdb_sequence(blender):
    seen, frames, _ = blender
    vdb = seen["vdb"]
    assert vdb["is_sequence"] and vdb["frame_duration"] == len(frames)
    for number in frames:
        got = vdb["frames"][str(number)]
        assert got["file"] == f"blast_{number:04d}.vdb"  # Blender's frame N is kazakami's N
        assert got["grids"] == {"density": "FLOAT", "temperature": "FLOAT",
                                "velocity": "VECTOR_FLOAT"}


def test_blender_imports_the_ply_attributes(blender):
    seen, frames, config = blender
    ply = seen["ply"]
    frame = frames[int(Path(config["ply"]).stem[-4:])]
    keep = (frame["kind"] == 1) | ((frame["kind"] == 0) & ~frame["pending"])
    assert ply["count"] == np.count_nonzero(keep)
    np.testing.assert_allclose(ply["position"], frame["position"][keep], rtol=1e-6)
    for axis, name in enumerate("xyz"):
        np.testing.assert_allclose(ply[f"velocity_{name}"], frame["velocity"][keep][:, axis],
                                   rtol=1e-6)
    for name in ("temperature", "radius", "kind", "id"):  # Blender reads them as floats
        np.testing.assert_allclose(ply[name], frame[name][keep], rtol=1e-6)


def test_cycles_renders_the_vdb_frame_as_glowing_fire(blender):
    seen, _, config = blender
    assert "BSDF_PRINCIPLED" not in seen["material"]  # removed: it renders the box solid
    assert "PRINCIPLED_VOLUME" in seen["material"]
    image = iio.imread(config["png"])[..., :3].astype(float)
    assert image.shape == (90, 160, 3)
    corner = image[:5, :5].reshape(-1, 3).mean(axis=0)  # the sky
    fire = image.reshape(-1, 3)
    glowing = fire[(fire[:, 0] > corner[0] + 40) & (fire[:, 0] > fire[:, 2] + 30)]
    assert len(glowing) > 20  # blackbody red-orange pixels, not a grey or solid box
