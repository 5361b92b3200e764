"""A tiny real run exported to every format once per session, and the real clients that read
the exports: OpenVDB's `vdb_print`, Blender's Python module (`bpy`, in its own venv), vtk."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numba
import pytest

import kazakami
from kazakami import Simulation, load_scene
from kazakami.export import export_run

REPO = Path(__file__).resolve().parents[2]
FORMATS = ("usd", "vdb", "ply", "vtk")


def require_client(found, what: str, how: str):
    """`found`, or skip with the reason (fail under CI, which must run every client)."""
    if found:
        return found
    message = f"{what} not found: {how}"
    if os.environ.get("CI"):
        pytest.fail(f"{message} (.ci/run installs it)")
    pytest.skip(message)


@pytest.fixture(scope="session")
def run_dir(tmp_path_factory) -> Path:
    """The demo scene in a 4 x 4 x 4 box, 5 frames at 10 fps, air in frames 0, 2 and 4."""
    out = tmp_path_factory.mktemp("export") / "blast"
    scene = load_scene("demo", overrides=[
        "scene.name='blast'", "scene.duration=0.4", "scene.fps=10", "air.settle='none'",
        "domain.size=[4, 4, 4]", "explosion[0].count=120", "explosion[0].position=[2, 1, 2]",
        "explosion[0].radius=0.6", "explosion[0].duration=0.2", "output.air_every=2",
    ])
    threads = numba.get_num_threads()
    numba.set_num_threads(1)  # a few hundred particles: threads cost more than they save
    try:
        kazakami.run(Simulation(scene), out, progress=False)
    finally:
        numba.set_num_threads(threads)
    return out


@pytest.fixture(scope="session")
def exported(run_dir) -> dict[str, list[Path]]:
    """Format -> the files `export_run` wrote (USD with the air)."""
    return {fmt: export_run(run_dir, fmt, output=run_dir / "export" / fmt,
                            air=fmt != "vdb", progress=False) for fmt in FORMATS}


@pytest.fixture(scope="session")
def vdb_print() -> str:
    return require_client(shutil.which("vdb_print"), "vdb_print",
                          "apt-get install libopenvdb-tools")


@pytest.fixture(scope="session")
def blender_python() -> Path:
    path = Path(os.environ.get("KAZAKAMI_BLENDER_PYTHON", REPO / ".venv-blender/bin/python"))
    return require_client(path if path.is_file() else None, f"Blender's Python ({path})",
                          "python3 -m venv .venv-blender && .venv-blender/bin/pip install "
                          "bpy==5.0.1, or set KAZAKAMI_BLENDER_PYTHON")
