"""Building tiny real runs for the comparison tests (imported by conftest and tests)."""

from __future__ import annotations

import shutil
from pathlib import Path

import numba
import numpy as np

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


def shifted_copy(src: Path, dst: Path, shift: float) -> Path:
    """Copy a run folder with its flames moved by ``shift`` along x in every frame."""
    shutil.copytree(src, dst)
    for path in sorted((dst / "frames").glob("frame_*.npz")):
        with np.load(path) as z:
            fields = {k: z[k] for k in z.files}
        flames = fields["kind"] == 1
        fields["position"][flames, 0] += np.float32(shift)
        np.savez(path, **fields)
    return dst
