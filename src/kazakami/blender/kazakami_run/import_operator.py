"""File > Import > kazakami run: the operator and its menu entry."""

from __future__ import annotations

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, StringProperty

from .run_folder import RunFolderError
from .scene_import import import_path, import_run


class IMPORT_SCENE_OT_kazakami_run(bpy.types.Operator):
    """Import a kazakami run folder: its exported fire, camera, frame range and frame rate"""

    bl_idname = "import_scene.kazakami_run"
    bl_label = "Import kazakami run"
    bl_options = {"REGISTER", "UNDO"}  # noqa: RUF012 (Blender reads a plain set)

    directory: StringProperty(name="Run folder", subtype="DIR_PATH")
    filter_folder: BoolProperty(default=True, options={"HIDDEN"})
    load: EnumProperty(
        name="Load",
        items=[("VOLUME", "Fire volume (VDB)", "RUN/export/NAME_NNNN.vdb with the fire material"),
               ("POINTS", "Flames as points (USD)", "RUN/export/NAME.usdc as a point cloud")],
        options={"ENUM_FLAG"}, default={"VOLUME"})
    density_scale: FloatProperty(
        name="Density scale", default=1.0, min=0.0, soft_max=10.0,
        description="Multiplies the run's [render] extinction (the smoke's density)")
    emission_scale: FloatProperty(
        name="Emission scale", default=1.0, min=0.0, soft_max=10.0,
        description="Multiplies the fire's blackbody emission")
    motion_blur: BoolProperty(
        name="Motion blur", default=True,
        description="Blur the volume along its velocity grid (Render > Motion Blur)")

    def invoke(self, context, event):
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        try:
            imported = import_run(import_path(self.directory), volume="VOLUME" in self.load,
                                  points="POINTS" in self.load,
                                  density_scale=self.density_scale,
                                  emission_scale=self.emission_scale,
                                  motion_blur=self.motion_blur)
        except RunFolderError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self.report({"INFO"}, imported.summary())
        return {"FINISHED"}


def menu_entry(self, context):
    self.layout.operator(IMPORT_SCENE_OT_kazakami_run.bl_idname, text="kazakami run (folder)")


def register():
    bpy.utils.register_class(IMPORT_SCENE_OT_kazakami_run)
    bpy.types.TOPBAR_MT_file_import.append(menu_entry)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(menu_entry)
    bpy.utils.unregister_class(IMPORT_SCENE_OT_kazakami_run)
