"""Building tiny real runs for the comparison tests (imported by conftest and tests)."""

from __future__ import annotations

import shutil
import tomllib
from pathlib import Path

import numba
import numpy as np
import tomli_w

from kazakami import Simulation, load_scene, run


def make_run(out: Path, size=(4, 4, 4), fps: float = 10, duration: float = 0.4,
             count: int = 100) -> Path:
    """A demo-scene run: a small fireball at x = 2 rising over a wall floor, no settle."""
    scene = load_scene("demo", overrides=[
        f"scene.duration={duration}", f"scene.fps={fps}", "air.settle='none'",
        f"domain.size=[{size[0]}, {size[1]}, {size[2]}]", f"explosion[0].count={count}",
        "explosion[0].position=[2, 1, 2]", "explosion[0].radius=0.6",
        "explosion[0].duration=0.2",
    ])
    # one thread: for a few thousand particles the parallel kernels' thread sync costs more
    # than it saves, badly so when other jobs hold the cores
    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        run(Simulation(scene), out, progress=False)
    finally:
        numba.set_num_threads(threads)
    return out


def rewrite_frames(run_dir: Path, change) -> None:
    """Apply ``change(fields)`` (a dict of a frame's arrays, edited in place) to every frame."""
    for path in sorted((run_dir / "frames").glob("frame_*.npz")):
        with np.load(path) as z:
            fields = {k: z[k] for k in z.files}
        change(fields)
        np.savez(path, **fields)


def edit_scene(run_dir: Path, change) -> None:
    """Apply ``change(doc)`` (the parsed scene.toml, edited in place) to a run's scene.toml."""
    doc = tomllib.loads((run_dir / "scene.toml").read_text())
    change(doc)
    (run_dir / "scene.toml").write_text(tomli_w.dumps(doc))


def shifted_copy(src: Path, dst: Path, shift: float) -> Path:
    """Copy a run folder with its flames moved by ``shift`` along x in every frame."""
    shutil.copytree(src, dst)

    def move(fields):
        flames = fields["kind"] == 1
        fields["position"][flames, 0] += np.float32(shift)

    rewrite_frames(dst, move)
    return dst


def gridded_copy(src: Path, dst: Path, step: float = 2.0**-10) -> Path:
    """Copy a run folder with every position rounded to a multiple of ``step`` (a power of
    two): adding a whole-number vector to such float32 positions, and taking it off again, is
    then exact."""
    shutil.copytree(src, dst)

    def snap(fields):
        fields["position"] = (np.round(fields["position"] / step) * step).astype(np.float32)

    rewrite_frames(dst, snap)
    return dst


def translated_copy(src: Path, dst: Path, vector) -> Path:
    """Copy a run folder with every particle and every explosion moved by ``vector`` (>= 0)
    and the box grown to [0, L + vector]: the same run, its source elsewhere in a larger box."""
    shutil.copytree(src, dst)
    v = np.asarray(vector, np.float64)

    def move(fields):
        fields["position"] = fields["position"] + v.astype(np.float32)
        fields["domain_size"] = fields["domain_size"] + v

    def move_scene(doc):
        doc["domain"]["size"] = (np.asarray(doc["domain"]["size"]) + v).tolist()
        for table in doc["explosion"]:
            table["position"] = (np.asarray(table["position"]) + v).tolist()

    rewrite_frames(dst, move)
    edit_scene(dst, move_scene)
    return dst


def reboxed_copy(src: Path, dst: Path, size, explosion) -> Path:
    """Copy a run folder with the box ``size`` and the first explosion at ``explosion``; the
    particles stay where they are (for tests of the common region only)."""
    shutil.copytree(src, dst)

    def rebox(fields):
        fields["domain_size"] = np.asarray(size, np.float64)

    def move_source(doc):
        doc["domain"]["size"] = list(size)
        doc["explosion"][0]["position"] = list(explosion)

    rewrite_frames(dst, rebox)
    edit_scene(dst, move_source)
    return dst
