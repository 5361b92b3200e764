"""Run inside Blender (not kazakami's Python) by `kazakami render --engine cycles`: import a run
with the add-on `kazakami_run` and render frames with Cycles on the CPU.

    blender --background --factory-startup --python cycles_frames.py -- CONFIG.json
    .venv-blender/bin/python cycles_frames.py CONFIG.json

It runs from a copy beside the add-on `kazakami_run`, in the folder CONFIG names `addon`; the
other keys: `run`, `pose` (the camera), `width`, `height`, `samples`, `motion_blur`, `frames`
([[number, png], ...]). Each PNG is written under a temporary name and renamed; then a line
`PROGRESS number seconds` goes to stdout.
"""

import json
import os
import sys
import time
from pathlib import Path

import bpy

PROGRESS = "kazakami-cycles-frame"

args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
config = json.loads(Path(args[0]).read_text())
sys.path.insert(0, config["addon"])  # its folder is on sys.path already when run from there
from kazakami_run.scene_import import import_run  # noqa: E402

bpy.ops.wm.read_factory_settings(use_empty=True)
import_run(config["run"], pose=config["pose"], motion_blur=config["motion_blur"])
scene = bpy.context.scene
scene.render.resolution_x, scene.render.resolution_y = config["width"], config["height"]
scene.cycles.device = "CPU"
scene.cycles.samples = config["samples"]
scene.cycles.use_denoising = False  # few samples of a soft volume: grain rather than smears
scene.render.image_settings.file_format = "PNG"
scene.render.image_settings.color_mode = "RGB"
for number, png in config["frames"]:
    start = time.perf_counter()
    png = Path(png)
    partial = png.with_name(f"{png.stem}.tmp{os.getpid()}{png.suffix}")  # as io/atomic.py
    scene.frame_set(number)
    scene.render.filepath = str(partial)
    bpy.ops.render.render(write_still=True)
    os.replace(partial, png)
    print(f"{PROGRESS} {number} {time.perf_counter() - start:.2f}", flush=True)
