"""Exporting a run into artists' tools: USD points, OpenVDB volumes, PLY and VTK (docs/export.md).

    export_run("runs/demo", "usd")                    # runs/demo/export/demo.usdc
    export_run("runs/demo", "vdb", frames="0:91:10", voxel_size=0.2)

One module per format (`usd`, `vdb`, `ply`, `vtk`) over the frame layer `source`. Their
libraries are the optional extra `kazakami[export]`; every file is written atomically.
"""

from __future__ import annotations

import math
from pathlib import Path

from .errors import ExportError, MissingLibrary
from .ply import write_ply
from .source import open_run
from .usd import write_usd
from .vdb import write_vdb
from .vtk import write_vtk

FORMATS = {"usd": write_usd, "vdb": write_vdb, "ply": write_ply, "vtk": write_vtk}

__all__ = ["FORMATS", "ExportError", "MissingLibrary", "export_run"]


def export_run(run, fmt: str, frames=None, output=None, *, air: bool = False,
               voxel_size: float | None = None, progress: bool = True) -> list[Path]:
    """Export the frames of run folder `run` as `fmt` ("usd", "vdb", "ply" or "vtk") into
    `output` (default `run/export`); return the paths written.

    `frames`: None (all), a spec like "0:100", "0:300:2" or "10,20", or frame numbers.
    `air`: also the air particles (USD: a prim of their own), in the frames that hold them
    (`[output] air_every`). `voxel_size`: the VDB voxel edge (default the run's
    `[render] voxel_size`).

    Raises `ExportError` on bad input (the message names the flag or file), `MissingLibrary`
    when the format's library is not installed, `OSError` when a file cannot be written.
    """
    if fmt not in FORMATS:
        raise ExportError(f"--format: expected one of {', '.join(FORMATS)}, got {fmt!r}")
    if voxel_size is not None and fmt != "vdb":
        raise ExportError(f"--voxel-size applies to --format vdb, not {fmt}")
    if voxel_size is not None and not (voxel_size > 0 and math.isfinite(voxel_size)):
        raise ExportError(f"--voxel-size must be a positive length, got {voxel_size}")
    if air and fmt == "vdb":
        raise ExportError("--air does not apply to --format vdb: its volumes are the flames'")
    source = open_run(run, frames, air)
    out = Path(run) / "export" if output is None else Path(output)
    if out.exists() and not out.is_dir():
        raise ExportError(f"-o {out} exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    if fmt == "vdb":
        return write_vdb(source, out, voxel_size, progress=progress)
    return FORMATS[fmt](source, out, progress=progress)
