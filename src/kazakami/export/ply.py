"""PLY: one binary `.ply` per frame, `NAME_0000.ply`, ... with one vertex per particle.

Vertex properties: `x`, `y`, `z`, `velocity_x`, `velocity_y`, `velocity_z`, `temperature`,
`radius` (float32), `kind` (uint8) and `id` (int32: PLY has no 64-bit integer, so a run whose
ids do not fit is refused). Blender reads every property as a float attribute, exact for ids
below 2^24.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io.atomic import atomic_open
from .errors import ExportError, require
from .source import RunFrames, frame_file

ID_MAX = np.iinfo(np.int32).max
VERTEX = [("x", "f4"), ("y", "f4"), ("z", "f4"), ("velocity_x", "f4"), ("velocity_y", "f4"),
          ("velocity_z", "f4"), ("temperature", "f4"), ("radius", "f4"), ("kind", "u1"),
          ("id", "i4")]


def write_ply(run: RunFrames, out_dir: Path, progress: bool = True) -> list[Path]:
    """Write one `.ply` per frame into `out_dir`; return their paths."""
    plyfile = require("plyfile", "plyfile", "ply")
    written = []
    for frame in run.progress("ply", progress):
        ids = frame["id"]
        if len(ids) and (ids.max() > ID_MAX or ids.min() < 0):
            raise ExportError(
                f"--format ply stores id as int32, but frame {frame.number} has ids up to "
                f"{int(ids.max()):,} (> {ID_MAX:,}); use --format usd or vtk (int64 ids)")
        vertex = np.empty(len(frame), dtype=VERTEX)
        for axis, name in enumerate("xyz"):
            vertex[name] = frame["position"][:, axis]
            vertex[f"velocity_{name}"] = frame["velocity"][:, axis]
        for name in ("temperature", "radius", "kind", "id"):
            vertex[name] = frame[name]
        data = plyfile.PlyData([plyfile.PlyElement.describe(vertex, "vertex")],
                               comments=[f"kazakami run {run.name}, frame {frame.number}, "
                                         f"t = {frame.time:.6g} s"])
        path = frame_file(out_dir, run.name, frame.number, ".ply")
        with atomic_open(path) as f:
            data.write(f)
        written.append(path)
    return written
