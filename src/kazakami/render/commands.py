"""``kazakami render`` and ``kazakami sheet`` subcommands.

The main CLI calls :func:`register` with its argparse subparsers object.
Each subcommand sets ``func(args) -> int``; bad input (missing folder, no
frames, bad ``--frames``, bad settings) prints one clear message to stderr
and returns 2 instead of raising. The renderer itself is imported inside the
commands, for the CLI's start-up time (a command loads only what it runs).
"""

from __future__ import annotations

import argparse
import math
import sys

from ..io.run_reader import read_run
from .errors import RenderError

BAD_INPUT = 2
VIEWS = ("front", "side", "top", "oblique")

RENDER_HELP = """\
Render the frames of a run folder OUT to images and a movie.

For each OUT/frames/frame_NNNNNN.npz the flame particles (and, with
--hot-air, air well above ambient temperature) are splatted into a voxel
grid and ray-marched with emission and absorption: hot cores glow
white-yellow, cooling flames orange and red, cold remains are dark smoke
that absorbs light.  Writes OUT/render/frame_NNNNNN.png and OUT/movie.mp4
(H.264).  Settings come from the [render] table of OUT/scene.toml; the
options below override them.  Frames that exist when the command starts are
rendered, so it can run while the simulation is still writing frames.
"""

RENDER_EPILOG = """\
frame selection (--frames): comma-separated frame numbers N and ranges
A:B or A:B:S (B excluded, like Python slices; ends may be left out).
  --frames 0:100        frames 0..99       --frames 50,100,150
  --frames 200:         from 200 on        --frames ::5   every 5th frame

camera (--camera): a view name for automatic framing of the domain
  front (default: from the z- side looking toward +z), side (from x-),
  top, oblique
or an eye position X,Y,Z (looking at the domain centre), or X,Y,Z:TX,TY,TZ
(eye and target), e.g. --camera 25,12,-40:25,8,10; write --camera=-5,4,3
when the spec starts with a minus sign.

examples:
  kazakami render runs/blast
  kazakami render runs/blast --width 1280 --height 720 --frames 0:300:2
  kazakami render runs/blast --camera oblique --hot-air --no-movie
  kazakami render runs/blast --dask 4      frames as tasks on 4 local Dask workers
  kazakami render runs/blast --scheduler tcp://10.0.0.5:8786   (docs/cluster.md)
  kazakami render runs/blast --engine cycles --samples 64   Blender's Cycles
"""

SHEET_HELP = """\
Make a contact sheet: one row per run folder, one column per frame, labelled
with the run name (the [scene] name, or the folder name) and the frame
number and time, for comparing runs (e.g. boundary settings) at a glance.
Tiles reuse OUT/render/frame_NNNNNN.png when it exists and is newer than
the frame file, and are rendered on the fly otherwise (always, when a look
option below is given).
"""

SHEET_EPILOG = """\
examples:
  kazakami sheet runs/open runs/wall runs/upwind --frames 50,100,150,200,250,300
  kazakami sheet runs/* --frames 0:301:50 -o figures/boundaries.png --tile-width 400
"""


def _vec3(text: str, what: str) -> tuple[float, float, float]:
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        vals = ()
    if len(vals) != 3 or not all(math.isfinite(v) for v in vals):
        raise RenderError(f"bad {what} {text!r}: expected three finite comma-separated "
                          "numbers X,Y,Z")
    return vals  # type: ignore[return-value]


def _camera_updates(spec: str | None) -> dict:
    if spec is None:
        return {}
    spec = spec.strip()
    if spec in VIEWS:
        return {"camera.view": spec, "_reset": True}
    if ":" in spec:
        eye, target = spec.split(":", 1)
        return {
            "camera.position": _vec3(eye, "--camera position"),
            "camera.target": _vec3(target, "--camera target"),
        }
    if spec and (spec[0].isdigit() or spec[0] in "-+."):
        return {"camera.position": _vec3(spec, "--camera position")}
    raise RenderError(
        f"bad --camera {spec!r}: expected one of {', '.join(VIEWS)}, X,Y,Z or X,Y,Z:TX,TY,TZ"
    )


def _fail(cmd: str, exc: Exception) -> int:
    """Bad input: one line on stderr and status 2, as `kazakami.cli_errors` answers it (this
    module is registered by the CLI and does not import it)."""
    print(f"kazakami: error: {exc}", file=sys.stderr)
    return BAD_INPUT


def _settings_for(args, base):
    from .run import override

    updates = _camera_updates(args.camera)
    reset = updates.pop("_reset", False)
    settings = base
    if reset:  # a view name means automatic framing, whatever the scene file says
        data = settings.model_dump()
        data["camera"]["position"] = None
        data["camera"]["target"] = None
        settings = type(settings).model_validate(data)
    return override(
        settings,
        **updates,
        **{
            "camera.fov": args.fov,
            "voxel_size": args.voxel_size,
            "exposure": args.exposure,
            "hot_air": args.hot_air,
            "fps": getattr(args, "fps", None),
        },
    )


def run_render(args) -> int:
    from ..executor import ExecutorError, executor_from_args
    from ..size_guard import check_image
    from .run import render_run

    try:
        executor = executor_from_args(args)
        info = read_run(args.out)
        settings = _settings_for(args, info.settings)
        check_image(args.width or settings.width, args.height or settings.height,
                    "--width/--height: one image")
        if args.engine == "cycles":  # through Blender (kazakami/blender/cycles.py)
            from ..blender.commands import run_cycles

            return run_cycles(args, settings, executor)
        if args.samples is not None or args.blender is not None:
            flag = "--samples" if args.samples is not None else "--blender"
            raise RenderError(f"{flag} applies to --engine cycles; the default engine is "
                              "kazakami's own (builtin)")
        paths = render_run(
            args.out,
            settings=settings,
            frames=args.frames,
            width=args.width,
            height=args.height,
            movie=not args.no_movie,
            progress=not args.quiet,
            skip_existing=args.skip_existing,
            executor=executor,
        )
    except (RenderError, ExecutorError) as exc:
        return _fail("render", exc)
    if not args.quiet:
        where = paths[0].parent if paths else args.out
        movie = "" if args.no_movie else f" and {args.out.rstrip('/')}/movie.mp4"
        print(f"wrote {len(paths)} frame(s) to {where}{movie}")
    return 0


def run_sheet(args) -> int:
    from .sheet import contact_sheet

    try:
        settings = None
        if any(v is not None
               for v in (args.camera, args.fov, args.voxel_size, args.exposure, args.hot_air)):
            settings = _settings_for(args, read_run(args.runs[0]).settings)
        labels = [s.strip() for s in args.labels.split(",")] if args.labels else None
        out = contact_sheet(
            args.runs,
            args.frames,
            args.output,
            settings=settings,
            width=args.tile_width,
            height=args.tile_height,
            labels=labels,
            rerender=args.rerender,
            progress=not args.quiet,
        )
    except RenderError as exc:
        return _fail("sheet", exc)
    if not args.quiet:
        print(f"wrote {out}")
    return 0


MAX_SIDE = 8192  # pixels, as the [render] table allows


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if not 8 <= v <= MAX_SIDE:
        raise argparse.ArgumentTypeError(f"{v} pixels; valid: 8 to {MAX_SIDE}")
    return v


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (v > 0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"{v}; valid: a finite number > 0")
    return v


def _look_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("look (override the [render] table)")
    g.add_argument(
        "--camera", metavar="SPEC",
        help="view name (front, side, top, oblique), X,Y,Z or X,Y,Z:TX,TY,TZ",
    )
    g.add_argument(
        "--fov", type=_positive_float, metavar="DEG", help="vertical field of view in degrees"
    )
    g.add_argument(
        "--voxel-size", type=_positive_float, metavar="L",
        help="voxel edge in length units (default 0.3)",
    )
    g.add_argument(
        "--exposure", type=_positive_float, metavar="X",
        help="brightness of the emission (default 1.2)",
    )
    g.add_argument(
        "--hot-air", action=argparse.BooleanOptionalAction, default=None,
        help="also show hot air (air above ambient + hot_air_threshold)",
    )


def _samples(text: str) -> int:
    if not text.strip().isdigit() or not 1 <= int(text) <= 65536:
        raise argparse.ArgumentTypeError(f"{text!r} samples; valid: a whole number, 1 to 65536")
    return int(text)


def _engine_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("engine (docs/export.md: Cycles through Blender)")
    g.add_argument(
        "--engine", choices=("builtin", "cycles"), default="builtin",
        help="builtin (default): kazakami's own ray marcher; cycles: Blender's Cycles on the "
             "run's VDB export (exported first when missing)",
    )
    g.add_argument(
        "--samples", type=_samples, metavar="N", help="Cycles samples per pixel (default 32)"
    )
    g.add_argument(
        "--blender", metavar="PATH",
        help="the Blender for --engine cycles: a blender program or a Python with bpy "
             "(default: $KAZAKAMI_BLENDER, blender on PATH, .venv-blender/bin/python)",
    )


def register(subparsers) -> None:
    """Add the ``render`` and ``sheet`` subcommands to an argparse subparsers object."""
    from ..executor import add_executor_args

    fmt = argparse.RawDescriptionHelpFormatter
    p = subparsers.add_parser(
        "render", help="render a run's frames to PNGs and a movie",
        description=RENDER_HELP, epilog=RENDER_EPILOG, formatter_class=fmt,
    )
    p.add_argument("out", metavar="OUT", help="run folder (holds frames/ and scene.toml)")
    p.add_argument(
        "--width", type=_positive_int, metavar="W", help="image width in pixels (default 640)"
    )
    p.add_argument(
        "--height", type=_positive_int, metavar="H", help="image height in pixels (default 360)"
    )
    p.add_argument(
        "--frames", metavar="SPEC", help="frames to render, e.g. 0:100 or 50,100 (default: all)"
    )
    _look_options(p)
    p.add_argument(
        "--fps", type=_positive_float, help="movie frame rate (default: [scene] fps, else 30)"
    )
    p.add_argument("--no-movie", action="store_true", help="write the PNGs only")
    p.add_argument(
        "--skip-existing", action="store_true",
        help="keep PNGs that are newer than their frame file (for re-running during a simulation)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    _engine_options(p)
    add_executor_args(p, jobs=False)
    p.set_defaults(func=run_render)

    s = subparsers.add_parser(
        "sheet", help="contact sheet comparing runs frame by frame",
        description=SHEET_HELP, epilog=SHEET_EPILOG, formatter_class=fmt,
    )
    s.add_argument("runs", nargs="+", metavar="OUT", help="run folders, one row each")
    s.add_argument(
        "--frames", required=True, metavar="SPEC", help="columns, e.g. 50,100,150 or 0:301:50"
    )
    s.add_argument("-o", "--output", default="sheet.png", help="output image (default sheet.png)")
    s.add_argument(
        "--tile-width", type=_positive_int, metavar="W", help="tile width in pixels (default 320)"
    )
    s.add_argument(
        "--tile-height", type=_positive_int, metavar="H", help="tile height (default: keep aspect)"
    )
    s.add_argument("--labels", metavar="A,B,...", help="row labels instead of the run names")
    s.add_argument(
        "--rerender", action="store_true", help="render every tile, ignoring OUT/render PNGs"
    )
    _look_options(s)
    s.add_argument("-q", "--quiet", action="store_true", help="no progress bar or summary")
    s.set_defaults(func=run_sheet)
