"""kazakami in Blender: the add-on `kazakami_run` (File > Import > kazakami run; `addon.py`
writes its installable zip) and rendering a run with Cycles (`cycles.py`, `kazakami render
--engine cycles`) through a Blender found by `locate.py`.

`kazakami_run/` is the extension as Blender runs it (bpy); everything else here runs in
kazakami's Python and starts Blender as a separate program.
"""
