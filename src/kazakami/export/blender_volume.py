"""Run inside Blender (not kazakami's Python): a kazakami VDB sequence as a glowing volume.

    blender --background --python blender_volume.py -- OUT/export/demo_0045.vdb fire.png

or, from Blender's Python, `import_volume(path)` and `fire_material(volume_object)`. The recipe
of docs/export.md: import the sequence, give it a Principled Volume whose density is the
`density` grid and whose blackbody emission follows the `temperature` grid, and remove the
Principled BSDF that a new material puts on Surface (it would render the volume's box solid).
"""

from __future__ import annotations

import sys
from pathlib import Path

import bpy

DENSITY = 2.5  # absorption per length unit at volume fraction 1, as kazakami's renderer
BLACKBODY = 1.0  # 1: Stefan-Boltzmann emission at the grid's temperature (K)


def import_volume(path: Path):
    """Import the VDB sequence that `path` belongs to; return the object. Blender's frame N
    shows kazakami's frame N (the file NAME_000N.vdb), as the USD import does."""
    path = Path(path)
    stem = path.stem.rstrip("0123456789")
    files = sorted(p.name for p in path.parent.glob(f"{stem}*{path.suffix}"))
    bpy.ops.object.volume_import(filepath=str(path.parent / files[0]),
                                 directory=str(path.parent),
                                 files=[{"name": name} for name in files])
    obj = bpy.context.object
    obj.data.frame_start, obj.data.frame_offset = 0, -1  # file #N at frame N, from N = 0
    return obj


def fire_material(obj) -> bpy.types.Material:
    """A volume material on `obj`: density from `density`, emission from `temperature`."""
    mat = bpy.data.materials.new("kazakami fire")  # Blender 5: a node tree from the start
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    for node in [n for n in nodes if n.type == "BSDF_PRINCIPLED"]:
        nodes.remove(node)  # a surface shader would render the volume's bounding box solid
    volume = nodes.new("ShaderNodeVolumePrincipled")
    volume.inputs["Density"].default_value = DENSITY
    volume.inputs["Density Attribute"].default_value = "density"
    volume.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)  # soot absorbs, scatters nothing
    volume.inputs["Blackbody Intensity"].default_value = BLACKBODY
    volume.inputs["Temperature Attribute"].default_value = "temperature"
    volume.inputs["Temperature"].default_value = 1.0  # it multiplies the grid's kelvin
    output = next(n for n in nodes if n.type == "OUTPUT_MATERIAL")
    links.new(volume.outputs["Volume"], output.inputs["Volume"])
    obj.data.materials.append(mat)
    return mat


def render(obj, frame: int, png: Path, width: int = 160, height: int = 90,
           samples: int = 16) -> None:
    """One Cycles (CPU) picture of `obj` at `frame` from the front (kazakami's -z), into `png`."""
    scene = bpy.context.scene
    scene.frame_set(frame)
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.cycles.max_bounces = 0  # emission and absorption only: no light to scatter
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.render.filepath = str(png)
    world = bpy.data.worlds.new("sky") if scene.world is None else scene.world
    scene.world = world
    world.color = (0.02, 0.02, 0.025)
    # kazakami's y is up; Blender's z is: turn the volume so that it stands up
    obj.rotation_euler = (1.5707963, 0.0, 0.0)
    bpy.context.view_layer.update()
    lo, hi = _world_bounds(obj.evaluated_get(bpy.context.evaluated_depsgraph_get()))
    centre = [(a + b) / 2 for a, b in zip(lo, hi)]
    size = max(b - a for a, b in zip(lo, hi))
    cam_data = bpy.data.cameras.new("camera")
    cam = bpy.data.objects.new("camera", cam_data)
    scene.collection.objects.link(cam)
    cam.location = (centre[0], centre[1] - 2.2 * size, centre[2])
    cam.rotation_euler = (1.5707963, 0.0, 0.0)  # look along +y (Blender), level
    scene.camera = cam
    bpy.ops.render.render(write_still=True)


def _world_bounds(obj):
    from mathutils import Vector

    corners = [obj.matrix_world @ Vector(c) for c in obj.bound_box]
    return ([min(c[i] for c in corners) for i in range(3)],
            [max(c[i] for c in corners) for i in range(3)])


if __name__ == "__main__":
    args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    vdb = Path(args[0])
    volume_object = import_volume(vdb)
    fire_material(volume_object)
    render(volume_object, int(vdb.stem[len(vdb.stem.rstrip("0123456789")):]), Path(args[1]),
           *map(int, args[2:5]))
