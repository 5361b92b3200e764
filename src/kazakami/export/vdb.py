"""OpenVDB: one `.vdb` per frame, `NAME_0000.vdb`, `NAME_0001.vdb`, ... (the frame number: a
sequence that Blender and Houdini recognise), built with the renderer's splatting.

Grids (float, fog volume): `density`, the flames' volume fraction; `temperature`, their
volume-weighted temperature (K); vec3 `velocity`, their volume-weighted velocity. Voxels where
the density is below `DENSITY_FLOOR` stay inactive (background 0). Files are written without
compression: xuvdb's Blosc output cannot be read by OpenVDB 10 or 12.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..io.atomic import atomic_path
from ..particles import FLAME
from ..render.splat import make_grid, smooth, splat
from .errors import ExportError, require
from .source import RunFrames, frame_file

DENSITY_FLOOR = 1e-4  # volume fraction below which a voxel is left out


def flame_fields(points, voxel: float, smoothing: int):
    """Splat the flames of `points` (a frame's `Points`) into `(grid, density, temperature,
    velocity)`: the renderer's grid over the box, volume fraction (nx, ny, nz), temperature
    (nx, ny, nz) and velocity (nx, ny, nz, 3), the last two volume-weighted means (0 where the
    density is 0).

    `splat` fills three channels (w_a, w_e, w_e x t) per call; two calls give the density, the
    temperature sum and the three velocity sums.
    """
    grid = make_grid(points.domain_size, voxel)
    flames = points.of_kind(FLAME)
    pos = np.ascontiguousarray(flames["position"], np.float32)
    volume = (4.0 / 3.0 * math.pi / voxel**3) * np.asarray(flames["radius"], np.float64) ** 3
    vel = np.asarray(flames["velocity"], np.float64)
    a = splat(pos, volume * vel[:, 0], volume, flames["temperature"], grid)  # vx, rho, T
    b = splat(pos, volume * vel[:, 1], volume * vel[:, 2], np.ones(len(pos)), grid)  # vy, vz
    for g in (a, b):
        smooth(g, grid, pos, smoothing)
    density = a[..., 1]
    inv = np.divide(1.0, density, out=np.zeros_like(density), where=density > 0)
    velocity = np.stack([a[..., 0], b[..., 0], b[..., 1]], axis=-1) * inv[..., None]
    return grid, density, a[..., 2] * inv, velocity


def write_vdb(run: RunFrames, out_dir: Path, voxel: float | None = None,
              progress: bool = True) -> list[Path]:
    """Write one `.vdb` per frame into `out_dir`; return their paths. `voxel`: the voxel edge
    (default the run's `[render] voxel_size`)."""
    require("xuvdb", "xuvdb", "vdb")
    from xuvdb import VdbGrid
    from xuvdb import write_vdb as write_vdb_file

    voxel = run.render.voxel_size if voxel is None else voxel
    written = []
    for frame in run.progress("vdb", progress):
        try:
            grid, density, temperature, velocity = flame_fields(frame, voxel,
                                                                run.render.smoothing)
        except ValueError as exc:  # a grid too large for the box
            raise ExportError(f"--voxel-size: {exc}") from None
        active = density >= DENSITY_FLOOR
        common = dict(voxel_size=voxel, origin_world=tuple(grid.origin + 0.5 * voxel),
                      active=active)
        grids = [
            VdbGrid.from_dense(np.where(active, density, 0), name="density",
                               grid_class="fog volume", **common),
            VdbGrid.from_dense(np.where(active, temperature, 0), name="temperature", **common),
            VdbGrid.from_dense(velocity * active[..., None], name="velocity",
                               background=(0.0, 0.0, 0.0), **common),
        ]
        path = frame_file(out_dir, run.name, frame.number, ".vdb")
        with atomic_path(path) as tmp:
            write_vdb_file(tmp, grids, blosc=False)
        written.append(path)
    return written
