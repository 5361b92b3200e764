"""Build the Blender scene of a kazakami run (bpy): `import_run(path, ...)`.

Everything the run brings hangs under one empty, `kazakami NAME`, turned by +90 degrees about
x: its children keep kazakami's coordinates (y up) and Blender shows them z up.
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass
from pathlib import Path

import bpy
from mathutils import Matrix, Vector

from .run_folder import (
    EXPORT_COMMAND,
    RunFolder,
    RunFolderError,
    camera_pose,
    camera_settings,
    read_run_folder,
)
from .vendor import blender_volume

Y_UP_TO_Z_UP = (math.pi / 2, 0.0, 0.0)
SUN_STRENGTH = 2.0  # lights the ground; the fire's black soot scatters nothing
GROUND_EXTENT = 50.0  # the ground plane reaches this many box sizes around the box
HOT = (600.0, 1800.0)  # K: the points glow from nothing at 600 K to full at 1800 K (the ramp's)
POINT_EMISSION = 5.0
# Cycles' Attribute node reads "temperature" as its own volume temperature, which points lack
# (the points rendered black): the material reads a copy under another name
SHADED_TEMPERATURE = "flame_temperature"


@dataclass
class Imported:
    run: RunFolder
    root: bpy.types.Object
    volume: bpy.types.Object | None
    points: bpy.types.Object | None
    camera: bpy.types.Object
    light: bpy.types.Object

    def summary(self) -> str:
        scene = bpy.context.scene
        parts = [f"frames {scene.frame_start}-{scene.frame_end}", f"{self.run.fps:g} fps"]
        if self.volume is not None:
            parts.append(f"{len(self.run.volumes)} VDB files")
        if self.points is not None:
            parts.append(self.run.points.name)
        return f"kazakami run {self.run.name}: " + ", ".join(parts)


def import_run(path, *, volume: bool = True, points: bool = False, density_scale: float = 1.0,
               emission_scale: float = 1.0, motion_blur: bool = True,
               pose: dict | None = None) -> Imported:
    """Import run folder `path` into the current scene: the VDB sequence (`volume`) and the
    USD flames (`points`) of `path/export`, frame range, fps and resolution, a camera, a sun
    and the ground. `pose`: the camera (`run_folder.camera_pose`), default the run's
    `[render]` camera. Raises `RunFolderError` when the exports asked for are missing."""
    if not (volume or points):
        raise RunFolderError("Load: choose the fire volume (VDB), the flames as points (USD) "
                             "or both")
    run = read_run_folder(path)
    if volume and not run.volumes:
        raise run.missing_exports(f"VDB files ({run.name}_NNNN.vdb)", EXPORT_COMMAND)
    if points and run.points is None:
        raise run.missing_exports(f"USD points ({run.name}.usdc)",
                                  EXPORT_COMMAND.replace("vdb", "usd"))
    scene = bpy.context.scene
    root = bpy.data.objects.new(f"kazakami {run.name}", None)
    scene.collection.objects.link(root)
    root.rotation_euler = Y_UP_TO_Z_UP
    render = run.render

    volume_object = points_object = None
    if volume:
        volume_object = _import_volume(run, root, density_scale, emission_scale, motion_blur)
    if points:
        points_object = _import_points(run, root, emission_scale)

    _frame_range_and_rate(scene, run, points_only=volume_object is None)
    scene.render.resolution_x = int(render.get("width", 640))
    scene.render.resolution_y = int(render.get("height", 360))
    scene.render.resolution_percentage = 100
    scene.render.engine = "CYCLES"
    # ray marching, as kazakami's renderer: Blender 5.0's unbiased volumes spent 11 s a frame
    # preparing this fire before the first sample (160x90 at 1 sample: 12 s against 1 s)
    scene.cycles.volume_biased = True
    scene.render.use_motion_blur = motion_blur
    with contextlib.suppress(TypeError):  # a colour management configuration without it
        scene.view_settings.view_transform = "Standard"  # [render] colours are display values
    if pose is None:
        pose = run_camera_pose(run, scene.render.resolution_x, scene.render.resolution_y)
    camera = _camera(scene, root, pose, max(run.domain_size))
    light = _sun(root, pose)
    _world(scene, render.get("background", (0.30, 0.34, 0.40)))
    if render.get("ground", True):
        _ground(root, run.domain_size, render.get("ground_color", (0.20, 0.19, 0.17)))
    return Imported(run, root, volume_object, points_object, camera, light)


def run_camera_pose(run: RunFolder, width: int, height: int) -> dict:
    """The pose of the run's `[render]` camera, framed by kazakami's own `make_camera` (a copy
    of `kazakami/render/camera.py` travels in the add-on's `vendor`)."""
    from .vendor.camera import make_camera

    return camera_pose(make_camera(camera_settings(run.render), run.domain_size, width, height))


def _child(obj, root) -> None:
    obj.parent = root
    obj.matrix_parent_inverse = Matrix.Identity(4)


def _import_volume(run: RunFolder, root, density_scale: float, emission_scale: float,
                   motion_blur: bool):
    first = next(iter(run.volumes.values()))
    obj = blender_volume.import_volume(first)
    obj.name = f"{run.name} fire"
    # every frame number up to the last one is inside the sequence, also when the export
    # started later or skipped frames (a frame without a file shows nothing)
    obj.data.is_sequence = True  # Blender makes no sequence of files with gaps between them
    obj.data.frame_duration = max(run.volumes) + 1
    material = blender_volume.fire_material(obj)
    shader = next(n for n in material.node_tree.nodes if n.type == "PRINCIPLED_VOLUME")
    shader.inputs["Density"].default_value = (
        float(run.render.get("extinction", blender_volume.DENSITY)) * density_scale)
    shader.inputs["Blackbody Intensity"].default_value = (
        float(run.render.get("emission", blender_volume.BLACKBODY)) * emission_scale)
    if motion_blur:
        obj.data.grids.load()  # the grid's name is checked against the loaded file's grids
        obj.data.velocity_grid = "velocity"
        obj.data.velocity_unit = "SECOND"  # kazakami's velocities are per simulated second
    _child(obj, root)
    return obj


def _import_points(run: RunFolder, root, emission_scale: float):
    before = set(bpy.data.objects)
    # without the stage's metersPerUnit Blender would scale it by 0.01 (centimetres)
    bpy.ops.wm.usd_import(filepath=str(run.points), apply_unit_conversion_scale=False,
                          set_frame_range=True)
    new = [o for o in bpy.data.objects if o not in before and o.type == "POINTCLOUD"]
    flames = next((o for o in new if o.name.startswith("flames")), new[0] if new else None)
    for obj in new:  # the root turns y up into z up: the importer's own turn would double it
        obj.rotation_euler = (0.0, 0.0, 0.0)
        obj.scale = (1.0, 1.0, 1.0)
        _child(obj, root)
        # the air of an `--air` export fills the box: kept, but hidden until asked for
        obj.hide_render = obj.hide_viewport = obj is not flames
    if flames is not None:
        _copy_attribute(flames, "temperature", SHADED_TEMPERATURE)
        # on the object, not its data: the Mesh Sequence Cache modifier that reads each frame
        # replaces the data, materials and all
        flames.data.materials.append(None)
        flames.material_slots[0].link = "OBJECT"
        flames.material_slots[0].material = _glow_material(emission_scale)
    return flames


def _copy_attribute(obj, name: str, copy: str) -> None:
    """A Geometry Nodes modifier on `obj` that stores point attribute `name` as `copy`."""
    tree = bpy.data.node_groups.new(f"kazakami {copy}", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    given, result = tree.nodes.new("NodeGroupInput"), tree.nodes.new("NodeGroupOutput")
    read = tree.nodes.new("GeometryNodeInputNamedAttribute")
    read.data_type = "FLOAT"
    read.inputs["Name"].default_value = name
    store = tree.nodes.new("GeometryNodeStoreNamedAttribute")
    store.data_type, store.domain = "FLOAT", "POINT"
    store.inputs["Name"].default_value = copy
    tree.links.new(given.outputs[0], store.inputs["Geometry"])
    tree.links.new(read.outputs["Attribute"], store.inputs["Value"])
    tree.links.new(store.outputs["Geometry"], result.inputs[0])
    obj.modifiers.new(f"kazakami {copy}", "NODES").node_group = tree


def _glow_material(emission_scale: float):
    """Points that glow with the blackbody colour of their temperature, brighter the hotter."""
    mat = bpy.data.materials.new("kazakami flames")
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    for node in [n for n in nodes if n.type == "BSDF_PRINCIPLED"]:
        nodes.remove(node)
    attribute = nodes.new("ShaderNodeAttribute")
    attribute.attribute_type = "GEOMETRY"
    attribute.attribute_name = SHADED_TEMPERATURE
    blackbody = nodes.new("ShaderNodeBlackbody")
    strength = nodes.new("ShaderNodeMapRange")
    strength.inputs["From Min"].default_value, strength.inputs["From Max"].default_value = HOT
    strength.inputs["To Max"].default_value = POINT_EMISSION * emission_scale
    emission = nodes.new("ShaderNodeEmission")
    links.new(attribute.outputs["Fac"], blackbody.inputs["Temperature"])
    links.new(attribute.outputs["Fac"], strength.inputs["Value"])
    links.new(blackbody.outputs["Color"], emission.inputs["Color"])
    links.new(strength.outputs["Result"], emission.inputs["Strength"])
    output = next(n for n in nodes if n.type == "OUTPUT_MATERIAL")
    links.new(emission.outputs["Emission"], output.inputs["Surface"])
    return mat


def _frame_range_and_rate(scene, run: RunFolder, points_only: bool) -> None:
    if not points_only:  # the USD importer sets the range of its stage itself
        scene.frame_start, scene.frame_end = min(run.volumes), max(run.volumes)
    scene.frame_set(scene.frame_start)
    # Blender's rate is fps / fps_base with an integer fps: 29.97 = 30 / 1.001
    scene.render.fps = max(1, round(run.fps))
    scene.render.fps_base = scene.render.fps / run.fps


def _orientation(pose: dict) -> Matrix:
    """Blender's camera looks down its local -z with +y up: columns right, up, -forward."""
    forward, up = Vector(pose["forward"]), Vector(pose["up"])
    right = forward.cross(up)
    return Matrix((right, up, -forward)).transposed()


def _camera(scene, root, pose: dict, size: float):
    data = bpy.data.cameras.new("kazakami camera")
    data.sensor_fit = "VERTICAL"  # kazakami's fov is the vertical one
    data.angle_y = math.radians(pose["fov"])
    # Blender's default 0.1-100 m would cut a large box and the ground's far side
    eye_distance = Vector(pose["eye"]).length
    data.clip_start, data.clip_end = 1e-3 * size, 4.0 * GROUND_EXTENT * size + eye_distance
    obj = bpy.data.objects.new("kazakami camera", data)
    scene.collection.objects.link(obj)
    obj.matrix_basis = Matrix.Translation(pose["eye"]) @ _orientation(pose).to_4x4()
    # kazakami's default picture is mirrored left-right (the paper's view): so is this camera
    if pose["mirrored"]:
        obj.scale = (-1.0, 1.0, 1.0)
    _child(obj, root)
    scene.camera = obj
    return obj


def _sun(root, pose: dict):
    data = bpy.data.lights.new("kazakami sun", "SUN")
    data.energy = SUN_STRENGTH
    obj = bpy.data.objects.new("kazakami sun", data)
    bpy.context.scene.collection.objects.link(obj)
    # from behind the camera, a little higher: the light a viewer has at their back
    tilt = Matrix.Rotation(math.radians(-25.0), 4, Vector(pose["forward"]).cross(
        Vector(pose["up"])))
    obj.matrix_basis = tilt @ _orientation(pose).to_4x4()
    _child(obj, root)
    return obj


def _linear(display) -> tuple[float, float, float, float]:
    """A display (sRGB) colour in [0, 1] as Blender's linear colour."""
    def channel(c):
        c = float(c)
        return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4
    return (*(channel(c) for c in display[:3]), 1.0)


def _world(scene, background) -> None:
    world = scene.world or bpy.data.worlds.new("kazakami sky")
    scene.world = world
    world.color = _linear(background)[:3]
    if world.node_tree is not None:
        sky = next((n for n in world.node_tree.nodes if n.type == "BACKGROUND"), None)
        if sky is not None:
            sky.inputs["Color"].default_value = _linear(background)


def _ground(root, domain_size, colour) -> None:
    """The plane y = 0 (kazakami's floor) around the box, as the built-in renderer draws."""
    lx, _, lz = domain_size
    reach = GROUND_EXTENT * max(domain_size)
    x0, x1, z0, z1 = lx / 2 - reach, lx / 2 + reach, lz / 2 - reach, lz / 2 + reach
    mesh = bpy.data.meshes.new("kazakami ground")
    # counter-clockwise seen from +y: the face's normal points up
    mesh.from_pydata([(x0, 0, z0), (x0, 0, z1), (x1, 0, z1), (x1, 0, z0)], [], [(0, 1, 2, 3)])
    obj = bpy.data.objects.new("kazakami ground", mesh)
    bpy.context.scene.collection.objects.link(obj)
    mat = bpy.data.materials.new("kazakami ground")
    bsdf = next(n for n in mat.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
    bsdf.inputs["Base Color"].default_value = _linear(colour)
    bsdf.inputs["Roughness"].default_value = 1.0
    mesh.materials.append(mat)
    _child(obj, root)


def import_path(path: str | Path) -> Path:
    """`path` as the run folder: a file inside the folder (or inside its export) means the
    folder."""
    path = Path(path)
    if path.is_file():
        path = path.parent
    if path.name == "export" and (path.parent / "scene.toml").is_file():
        path = path.parent
    return path
