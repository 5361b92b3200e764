"""kazakami run: a Blender extension (4.2+) that imports a kazakami run folder.

File > Import > kazakami run (a run folder): the VDB fire of `RUN/export` with its material,
the USD flames as a point cloud on request, the run's frame range and frame rate, y up turned
into z up, a camera and a light placed as kazakami's `[render]` camera, and motion blur from
the `velocity` grid. Built into a zip by `kazakami blender-addon -o FILE.zip`.

The operator's module is imported in `register()`, not here, so that kazakami itself can read
`run_folder` (no bpy) from this package.
"""


def register():
    from . import import_operator

    import_operator.register()


def unregister():
    from . import import_operator

    import_operator.unregister()
