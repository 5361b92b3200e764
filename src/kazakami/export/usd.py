"""USD: one `.usdc` per run, the flames (and the air on request) as time-sampled points.

`/kazakami/flames` (and `/kazakami/air`) are `UsdGeomPoints` with, at time code = frame number:
`points`, `velocities` (per second; renderers use them for motion blur), `widths` = 2 r, an
`extent`, `ids` (int64), and vertex primvars `temperature` (K, float) and `kind` (int). The
stage's time codes and frames per second are the run's fps; its start and end are the first and
last frame exported. The air of a flames-only frame ([output] air_every) repeats the last
frame that held it.

The id is the schema's own `ids` attribute, not an int64 primvar: Blender 5.0's importer stops
reading a point cloud's primvars at the first one whose type it cannot convert (int64), which
would lose `temperature` and `kind`. (Blender 5.0.1 shows no id either way.)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io.atomic import atomic_path
from ..particles import AIR, FLAME
from .errors import require
from .source import RunFrames

ROOT = "/kazakami"
PRIMS = {FLAME: "flames", AIR: "air"}


def write_usd(run: RunFrames, out_dir: Path, progress: bool = True) -> list[Path]:
    """Write `out_dir/NAME.usdc`; return [its path]."""
    require("pxr", "usd-core", "usd")
    from pxr import Gf, Sdf, Usd, UsdGeom, Vt

    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    # the model's lengths are metres (g = 9.8); a stage without it reads as centimetres
    UsdGeom.SetStageMetersPerUnit(stage, UsdGeom.LinearUnits.meters)
    stage.SetDefaultPrim(UsdGeom.Xform.Define(stage, ROOT).GetPrim())
    stage.SetTimeCodesPerSecond(run.fps)
    stage.SetFramesPerSecond(run.fps)
    stage.SetStartTimeCode(run.numbers[0])
    stage.SetEndTimeCode(run.numbers[-1])

    kinds = [FLAME, AIR] if run.air else [FLAME]
    prims = {}
    for kind in kinds:
        points = UsdGeom.Points.Define(stage, f"{ROOT}/{PRIMS[kind]}")
        api = UsdGeom.PrimvarsAPI(points)
        vertex = UsdGeom.Tokens.vertex
        prims[kind] = (points, {
            "temperature": api.CreatePrimvar("temperature", Sdf.ValueTypeNames.FloatArray, vertex),
            "kind": api.CreatePrimvar("kind", Sdf.ValueTypeNames.IntArray, vertex),
        })

    air = None  # the last frame that held the air
    for frame in run.progress("usd", progress):
        t = Usd.TimeCode(frame.number)
        air = frame if frame.has_air else air
        for kind, (points, primvars) in prims.items():
            # a flames-only frame repeats the last air (crate files store it once): USD would
            # interpolate between different particles' rows otherwise
            source = frame if kind == FLAME else air
            if source is None:
                continue
            p = source.of_kind(kind)
            pos = np.ascontiguousarray(p["position"], np.float32)
            radius = np.asarray(p["radius"], np.float32)
            points.GetPointsAttr().Set(Vt.Vec3fArray.FromNumpy(pos), t)
            points.GetVelocitiesAttr().Set(
                Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(p["velocity"], np.float32)), t)
            points.GetWidthsAttr().Set(Vt.FloatArray.FromNumpy(2.0 * radius), t)
            if len(p):
                lo, hi = (pos - radius[:, None]).min(axis=0), (pos + radius[:, None]).max(axis=0)
            else:
                lo = hi = np.zeros(3, np.float32)
            points.GetExtentAttr().Set(Vt.Vec3fArray([Gf.Vec3f(*map(float, lo)),
                                                      Gf.Vec3f(*map(float, hi))]), t)
            primvars["temperature"].Set(Vt.FloatArray.FromNumpy(
                np.asarray(p["temperature"], np.float32)), t)
            primvars["kind"].Set(Vt.IntArray.FromNumpy(np.asarray(p["kind"], np.int32)), t)
            points.GetIdsAttr().Set(Vt.Int64Array.FromNumpy(np.asarray(p["id"], np.int64)), t)

    path = out_dir / f"{run.name}.usdc"
    with atomic_path(path) as tmp:
        if not stage.GetRootLayer().Export(str(tmp)):
            raise OSError(f"USD could not write {tmp}")
    return [path]
