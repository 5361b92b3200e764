"""The command line's Blender parts: `kazakami render RUN --engine cycles` (called by
`render/commands.py`) and `kazakami blender-addon -o FILE.zip`."""

from __future__ import annotations

import sys
from pathlib import Path

from ..cli_errors import BAD_INPUT, FAILURE, error

# `render` flags of the built-in renderer's look that Cycles has no counterpart for
BUILTIN_ONLY = {"exposure": "--exposure", "hot_air": "--hot-air", "skip_existing":
                "--skip-existing"}


def run_cycles(args, settings, executor) -> int:
    """`kazakami render --engine cycles` with the parsed `args`, the run's `settings` (the look
    flags applied) and the `executor` of --dask/--scheduler."""
    from ..executor import ExecutorError
    from ..export import ExportError, MissingLibrary
    from ..render.errors import RenderError
    from .cycles import DEFAULT_SAMPLES, BlenderFailed, render_run_cycles
    from .locate import NoBlender, find_blender

    given = [flag for key, flag in BUILTIN_ONLY.items() if getattr(args, key, None)]
    if given:
        return error(f"{given[0]} applies to --engine builtin only; --engine cycles takes "
                     "--samples, --width/--height, --frames, --camera, --fov, --voxel-size",
                     BAD_INPUT)
    try:
        blender = find_blender(args.blender)
        paths = render_run_cycles(args.out, blender, settings=settings, frames=args.frames,
                                  width=args.width, height=args.height,
                                  samples=args.samples or DEFAULT_SAMPLES,
                                  voxel_size=args.voxel_size, movie=not args.no_movie,
                                  progress=not args.quiet, executor=executor)
    except (NoBlender, MissingLibrary, BlenderFailed) as exc:
        return error(str(exc), FAILURE)
    except (RenderError, ExportError, ExecutorError) as exc:
        return error(str(exc), BAD_INPUT)
    if not args.quiet:
        movie = "" if args.no_movie else f" and {args.out.rstrip('/')}/movie.mp4"
        print(f"wrote {len(paths)} Cycles frame(s) to {paths[0].parent}{movie}")
    return 0


def cmd_blender_addon(args) -> int:
    from .addon import write_addon_zip

    if not args.output.endswith(".zip") or Path(args.output).is_dir():
        return error(f"-o {args.output}: expected the name of a .zip file to write", BAD_INPUT)
    path = write_addon_zip(args.output)
    print(f"wrote {path}: in Blender 4.2 or later, Edit > Preferences > Get Extensions > "
          "(menu) Install from Disk, then File > Import > kazakami run", file=sys.stderr)
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "blender-addon", help="write the Blender add-on (File > Import > kazakami run) as a zip",
        description="Write the Blender 4.2+ extension 'kazakami run' as an installable zip: "
                    "File > Import > kazakami run opens a run folder with its exports (VDB "
                    "fire, USD flames), frame range, frame rate and camera (docs/export.md).")
    p.add_argument("-o", "--output", metavar="FILE.zip", default="kazakami_run.zip",
                   help="the zip to write (default kazakami_run.zip)")
    p.set_defaults(func=cmd_blender_addon)
