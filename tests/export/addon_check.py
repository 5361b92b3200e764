"""Run by Blender's Python (bpy 5.0.1, its own venv): install the add-on zip as a user would,
import a run folder without exports and one with them through File > Import's operator, and
write what Blender then holds as JSON for the pytest test (test_blender_addon.py).

    BLENDER_USER_RESOURCES=DIR .venv-blender/bin/python addon_check.py CONFIG.json RESULT.json
"""

import json
import sys
from pathlib import Path

import bpy
from mathutils import Vector

config = json.loads(Path(sys.argv[1]).read_text())
result = {}

bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.extensions.package_install_files(filepath=config["zip"], repo="user_default",
                                         enable_on_install=True)
result["addons"] = sorted(bpy.context.preferences.addons.keys())
result["operator"] = hasattr(bpy.ops.import_scene, "kazakami_run")
menu = bpy.types.TOPBAR_MT_file_import._dyn_ui_initialize()
result["menu"] = [f.__module__ for f in menu]

try:
    bpy.ops.import_scene.kazakami_run(directory=config["bare_run"])
    result["bare"] = None
except RuntimeError as exc:  # the operator's ERROR report
    result["bare"] = str(exc)

status = bpy.ops.import_scene.kazakami_run(directory=config["run"], load={"VOLUME", "POINTS"},
                                           density_scale=2.0, emission_scale=3.0)
result["status"] = sorted(status)
scene = bpy.context.scene
result["scene"] = {"frame_start": scene.frame_start, "frame_end": scene.frame_end,
                   "fps": scene.render.fps, "fps_base": scene.render.fps_base,
                   "resolution": [scene.render.resolution_x, scene.render.resolution_y],
                   "motion_blur": scene.render.use_motion_blur,
                   "engine": scene.render.engine,
                   "view_transform": scene.view_settings.view_transform,
                   "volume_biased": scene.cycles.volume_biased}

volume = next(o for o in bpy.data.objects if o.type == "VOLUME")
nodes = volume.data.materials[0].node_tree.nodes
shader = next(n for n in nodes if n.type == "PRINCIPLED_VOLUME")
result["volume"] = {
    "nodes": sorted(n.type for n in nodes),
    "density_attribute": shader.inputs["Density Attribute"].default_value,
    "temperature_attribute": shader.inputs["Temperature Attribute"].default_value,
    "density": shader.inputs["Density"].default_value,
    "blackbody": shader.inputs["Blackbody Intensity"].default_value,
    "velocity_grid": volume.data.velocity_grid,
    "up": list(volume.matrix_world.to_3x3() @ Vector((0.0, 1.0, 0.0))),  # kazakami's y
    "files": {},
}
for frame in config["frames"]:
    scene.frame_set(frame)
    grids = volume.evaluated_get(bpy.context.evaluated_depsgraph_get()).data.grids
    grids.load()
    result["volume"]["files"][str(frame)] = Path(grids.frame_filepath).name

points = next(o for o in bpy.data.objects if o.type == "POINTCLOUD")
scene.frame_set(config["points_frame"])
evaluated = points.evaluated_get(bpy.context.evaluated_depsgraph_get())
result["points"] = {"name": points.name,
                    "world": [list(evaluated.matrix_world @ p.co) for p in evaluated.data.points]}

camera = scene.camera
result["camera"] = None if camera is None else {
    "type": camera.type,
    "location": list(camera.matrix_world.translation),
    "forward": list((camera.matrix_world.to_3x3() @ Vector((0.0, 0.0, -1.0))).normalized()),
    "up": list((camera.matrix_world.to_3x3() @ Vector((0.0, 1.0, 0.0))).normalized()),
    "angle_y": camera.data.angle_y, "sensor_fit": camera.data.sensor_fit,
    "determinant": camera.matrix_world.to_3x3().determinant(),
}
result["lights"] = [o.data.type for o in bpy.data.objects if o.type == "LIGHT"]

# the flames alone, rendered: they glow orange (a blackbody), not grey (an unlit default)
for obj in list(bpy.data.objects):  # factory settings would disable the add-on too
    bpy.data.objects.remove(obj)
bpy.ops.import_scene.kazakami_run(directory=config["run"], load={"POINTS"})
scene = bpy.context.scene
scene.frame_set(config["points_frame"])
scene.cycles.samples, scene.cycles.device = 2, "CPU"
scene.render.resolution_x, scene.render.resolution_y = 96, 54
scene.render.filepath = config["points_png"]
bpy.ops.render.render(write_still=True)

bpy.ops.preferences.addon_disable(module=next(a for a in result["addons"]
                                              if a.endswith("kazakami_run")))
result["unregistered"] = not hasattr(bpy.types, "IMPORT_SCENE_OT_kazakami_run")

Path(sys.argv[2]).write_text(json.dumps(result))
