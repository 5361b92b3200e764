"""Run by Blender's Python (bpy 5.0.1, its own venv): import a run's USD, VDB and PLY exports and
render one VDB frame with Cycles, then write what Blender saw as JSON for the pytest test.

    .venv-blender/bin/python blender_check.py CONFIG.json RESULT.json
"""

import json
import sys
from pathlib import Path

import bpy
import numpy as np

config = json.loads(Path(sys.argv[1]).read_text())
sys.path.insert(0, config["recipe_dir"])  # kazakami/export/blender_volume.py, the docs' recipe
import blender_volume  # noqa: E402


def attributes(data, names):
    out = {}
    for name in names:
        attr = data.attributes.get(name)
        if attr is None:
            continue
        width = 3 if attr.data_type == "FLOAT_VECTOR" else 1
        values = np.zeros(len(attr.data) * width, np.float64)
        attr.data.foreach_get("vector" if width == 3 else "value", values)
        out[name] = values.reshape(-1, width).squeeze(-1 if width == 1 else None).tolist()
    return out


def fresh():
    bpy.ops.wm.read_factory_settings(use_empty=True)


result = {}
POINT_ATTRIBUTES = ("position", "radius", "velocity", "temperature", "kind", "id")

fresh()
bpy.ops.wm.usd_import(filepath=config["usd"])
usd = {"objects": sorted(o.name for o in bpy.data.objects if o.type == "POINTCLOUD"),
       "frame_start": bpy.context.scene.frame_start, "frame_end": bpy.context.scene.frame_end,
       "frames": {}, "scale": {}}
for obj in (o for o in bpy.data.objects if o.type == "POINTCLOUD"):
    usd["scale"][obj.name] = list(obj.matrix_world.to_scale())
    usd["frames"][obj.name] = {}
    for frame in config["frames"]:
        bpy.context.scene.frame_set(frame)
        data = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
        usd["frames"][obj.name][str(frame)] = {"count": len(data.points),
                                               **attributes(data, POINT_ATTRIBUTES)}
result["usd"] = usd

fresh()
volume = blender_volume.import_volume(Path(config["vdb"]))
grids = {}
for frame in config["frames"]:
    bpy.context.scene.frame_set(frame)
    evaluated = volume.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    evaluated.grids.load()
    grids[str(frame)] = {"file": Path(evaluated.grids.frame_filepath).name,
                         "grids": {g.name: g.data_type for g in evaluated.grids}}
result["vdb"] = {"is_sequence": volume.data.is_sequence,
                 "frame_duration": volume.data.frame_duration, "frames": grids}

fresh()
bpy.ops.wm.ply_import(filepath=config["ply"])
mesh = bpy.context.object.data
result["ply"] = {"count": len(mesh.vertices),
                 "position": [list(v.co) for v in mesh.vertices],
                 **attributes(mesh, ("velocity_x", "velocity_y", "velocity_z", "temperature",
                                     "radius", "kind", "id"))}

fresh()
volume = blender_volume.import_volume(Path(config["vdb"]))
material = blender_volume.fire_material(volume)
blender_volume.render(volume, config["render_frame"], Path(config["png"]), 160, 90, 4)
result["material"] = sorted(node.type for node in material.node_tree.nodes)

Path(sys.argv[2]).write_text(json.dumps(result))
