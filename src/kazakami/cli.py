"""The `kazakami` command line: thin commands over the Python API.

Exit status: 0 on success, 2 on bad input (scene, flags, output folder), 1 when a run fails,
130 when a run was stopped with Ctrl-C (after writing a checkpoint).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from . import __version__
from .scene import SceneError, builtin_names, load_scene

BAD_INPUT, FAILURE, INTERRUPTED = 2, 1, 130
BYTES_PER_PARTICLE = 250  # measured 237-241 B above the baseline on Fig. 9(a) (performance.md)


def _error(msg: str, status: int) -> int:
    print(f"kazakami: error: {msg}", file=sys.stderr)
    return status


def _load(args) -> object:
    overrides = list(args.set or [])
    if getattr(args, "duration", None) is not None:
        overrides.append(f"scene.duration={args.duration}")
    resolution = getattr(args, "resolution", None)
    return load_scene(args.scene, overrides=overrides,
                      resolution=1.0 if resolution is None else resolution)


# ----------------------------------------------------------------------------- commands
def cmd_run(args) -> int:
    from .runner import OutputFolderError, prepare_output, resume_simulation
    from .simulation import Simulation

    try:
        if args.resume:
            if args.scene or args.set or args.duration is not None or args.resolution is not None:
                return _error("--resume OUT takes no SCENE, --set, --duration or --resolution: "
                              "the run continues with its own scene.toml", BAD_INPUT)
            print(f"resuming {args.resume}", file=sys.stderr)
            sim, summary = resume_simulation(Path(args.resume), progress=not args.quiet)
            out = Path(args.resume)
        else:
            if not args.scene:
                return _error("run needs a SCENE (a .toml path or a built-in name; see "
                              "'kazakami scenes') or --resume OUT", BAD_INPUT)
            scene = _load(args)
            out = Path(args.output or Path("runs") / scene.scene.name)
            prepare_output(out, force=args.force)
            sim = Simulation(scene, progress=not args.quiet)
            _print_settle(sim)
            summary = sim.run(out, progress=not args.quiet)
    except SceneError as exc:
        return _error(str(exc), BAD_INPUT)
    except OutputFolderError as exc:
        return _error(str(exc), BAD_INPUT)
    except Exception as exc:  # a failure of the run itself
        return _error(f"run failed: {type(exc).__name__}: {exc}", FAILURE)
    c = sim.counts()
    print(f"{'stopped' if summary.interrupted else 'finished'}: {summary.frames} frames, "
          f"{summary.steps} steps in {summary.wall_time:.1f} s; air {c['n_air']}, flame "
          f"{c['n_flame']}, pending {c['n_pending']} -> {out}")
    if summary.interrupted:
        print(f"continue with: kazakami run --resume {out}")
        return INTERRUPTED
    return 0


def _print_settle(sim) -> None:
    s = sim.settle
    if s.method == "fire":
        print(f"settle ({sim.scene.air.packing} start): {s.iterations} force evaluations, "
              f"{s.removed} air fewer than the lattice, max |a| "
              f"{s.max_acceleration:.2g}, {s.seconds:.1f} s{' (cached)' if s.cached else ''}",
              file=sys.stderr)


def scene_info(scene) -> dict:
    """The numbers `kazakami info` prints."""
    from .io.frames import FrameLayout
    from .lattice import lattice_for
    from .simulation import frame_count

    lat = lattice_for(scene)
    air, wall = lat.counts()
    flames = sum(e.count for e in scene.explosion)
    return {
        "name": scene.scene.name,
        "domain_size": [round(v, 6) for v in lat.size],
        "requested_size": list(scene.domain.size),
        "positions_per_axis": list(lat.positions_per_axis),
        "spacing": lat.spacing,
        "r_air": lat.r_air,
        "walls": list(lat.walls),
        "faces": {f: (r.type if r.inflow is None else f"{r.type}+{r.inflow}")
                  for f, r in scene.boundary.faces.items()},
        "air": air,
        "wall": wall,
        "flame": flames,
        "settle": scene.air.settle,
        "memory_estimate_bytes": int((air + wall + flames) * BYTES_PER_PARTICLE),
        "output_estimate_bytes": FrameLayout.of(scene.output, frame_count(scene))
        .expected_bytes(air + wall + flames, flames),
    }


def cmd_info(args) -> int:
    try:
        scene = _load(args)
    except SceneError as exc:
        return _error(str(exc), BAD_INPUT)
    info = scene_info(scene)
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    n = info["positions_per_axis"]
    print(f"scene        {info['name']}")
    print(f"domain       {' x '.join(f'{v:.4f}' for v in info['domain_size'])} "
          f"(requested {' x '.join(str(v) for v in info['requested_size'])})")
    print(f"lattice      {n[0]} x {n[1]} x {n[2]} positions, spacing {info['spacing']:.6f}")
    print(f"r_air        {info['r_air']:.6f}")
    print("faces        " + ", ".join(f"{f} {r}" for f, r in info["faces"].items()))
    print(f"particles    {info['air']:,} air, {info['wall']:,} wall, {info['flame']:,} flame "
          f"(emitted)")
    print(f"memory       ~{info['memory_estimate_bytes'] / 2**20:,.0f} MiB (estimate)")
    print(f"output       ~{info['output_estimate_bytes'] / 2**20:,.0f} MiB of frames and "
          "checkpoints (estimate, [output] air_every and compress)")
    return 0


def cmd_scenes(args) -> int:
    from .scene.paper import TABLE1_RUNS

    print("built-in scenes (kazakami's defaults: settled atmosphere, smoothed upwind inflow):")
    for name in builtin_names():
        scene = load_scene(name)
        print(f"  {name:14s} {scene.scene.description}")
    print("\nthe paper's runs of Table 1 (NAME-inflow, NAME-periodic, NAME-upwind: the paper's "
          "rules literally,\nlattice not settled, upwind variant 'paper'):")
    for figure, name in TABLE1_RUNS:
        print(f"  {name:14s} Table 1 row {figure}")
    return 0


def cmd_demo(args) -> int:
    args.scene = "demo"
    args.set = args.set or []
    args.resume = None
    args.duration = None
    args.resolution = None
    args.output = args.output or "runs/demo"
    status = cmd_run(args)
    if status != 0 or args.no_render:
        return status
    try:
        from .render import render_run
    except ImportError as exc:  # pragma: no cover - the renderer ships with the package
        return _error(f"renderer unavailable: {exc}", FAILURE)
    render_run(Path(args.output), progress=not args.quiet)
    print(f"movie: {Path(args.output) / 'movie.mp4'}")
    return 0


def cmd_experiment(args) -> int:
    from .analysis.errors import AnalysisError
    from .experiment import ExperimentError, plan_for, run_experiment
    from .experiment.execute import ExperimentInterrupted
    from .experiment.report import write_experiment_report
    from .runner import OutputFolderError

    try:
        plan = plan_for(args.experiment)
    except KeyError as exc:
        return _error(exc.args[0], BAD_INPUT)
    if args.jobs < 1:
        return _error(f"--jobs: expected a whole number >= 1, got {args.jobs}", BAD_INPUT)
    resolution = 1.0 if args.resolution is None else args.resolution
    out = Path(args.output or Path("experiments") / (
        plan.name if resolution == 1.0 else f"{plan.name}-r{resolution:g}"))
    overrides = list(args.set or [])
    if args.duration is not None:
        overrides.append(f"scene.duration={args.duration}")
    try:
        folders = run_experiment(plan, out, resolution=resolution, jobs=args.jobs,
                                 overrides=overrides, progress=not args.quiet)
        report = write_experiment_report(plan, folders, out / "report", resolution=resolution,
                                         sheets=not args.no_sheets)
    except (SceneError, ExperimentError, OutputFolderError) as exc:
        return _error(str(exc), BAD_INPUT)
    except ExperimentInterrupted as exc:
        print(f"kazakami: experiment stopped ({exc}); run the same command to continue",
              file=sys.stderr)
        return INTERRUPTED
    except AnalysisError as exc:  # the runs are ours: a report that cannot be made is a failure
        return _error(f"experiment report: {exc}", FAILURE)
    print(f"report: {report}")
    return 0


def cmd_export(args) -> int:
    from .export import ExportError, MissingLibrary, export_run

    try:
        paths = export_run(args.run, args.format, frames=args.frames, output=args.output,
                           air=args.air, voxel_size=args.voxel_size, progress=not args.quiet)
    except MissingLibrary as exc:
        return _error(str(exc), FAILURE)
    except ExportError as exc:
        return _error(str(exc), BAD_INPUT)
    except OSError as exc:
        return _error(f"export failed: {exc}", FAILURE)
    print(f"wrote {len(paths)} file{'s' * (len(paths) != 1)} into {paths[0].parent}")
    return 0


# ----------------------------------------------------------------------------- parser
def _add_scene_args(p: argparse.ArgumentParser, scene_required: bool = True) -> None:
    p.add_argument("scene", nargs=None if scene_required else "?", metavar="SCENE",
                   help="a scene file (.toml) or a built-in scene name ('kazakami scenes')")
    p.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE",
                   help="override a scene key (TOML value syntax), e.g. --set scene.duration=2 "
                        "or --set 'explosion[0].count=500'; repeatable")
    p.add_argument("--resolution", type=float, metavar="F",
                   help="coarser preview, 0 < F <= 1: particles 1/F^3 heavier (radius and "
                        "spacing x 1/F), flame counts x F^3, c_int and c_vis x 1/F^3 "
                        "(docs/reproduction.md)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="kazakami",
        description="Explosion animations with a particle method and the upwind inflow "
                    "boundary condition.")
    parser.add_argument("--version", action="version", version=f"kazakami {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    run = sub.add_parser("run", help="simulate a scene into an output folder",
                         description="Simulate SCENE and write frames, log.csv and checkpoints "
                                     "into OUT.")
    _add_scene_args(run, scene_required=False)
    run.add_argument("-o", "--output", metavar="OUT", help="output folder (default runs/NAME)")
    run.add_argument("--duration", type=float, metavar="T", help="simulated seconds (overrides "
                     "scene.duration)")
    run.add_argument("--resume", metavar="OUT", help="continue the stopped run in OUT")
    run.add_argument("--force", action="store_true", help="replace a run already in OUT")
    run.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    run.set_defaults(func=cmd_run)

    info = sub.add_parser("info", help="domain, lattice and particle counts of a scene",
                          description="Print the rounded domain, lattice, r_air, particle counts "
                                      "and a memory estimate of SCENE.")
    _add_scene_args(info)
    info.add_argument("--json", action="store_true", help="print JSON")
    info.set_defaults(func=cmd_info)

    scenes = sub.add_parser("scenes", help="list the built-in scenes",
                            description="List the built-in scenes, one line each.")
    scenes.set_defaults(func=cmd_scenes)

    demo = sub.add_parser("demo", help="run the demo scene and render its movie",
                          description="Run the built-in demo scene into OUT and render "
                                      "OUT/movie.mp4.")
    demo.add_argument("-o", "--output", metavar="OUT", help="output folder (default runs/demo)")
    demo.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE",
                      help="override a demo scene key")
    demo.add_argument("--force", action="store_true", help="replace a run already in OUT")
    demo.add_argument("--no-render", action="store_true", help="simulate only")
    demo.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    demo.set_defaults(func=cmd_demo)

    experiment = sub.add_parser(
        "experiment", help="run one of the paper's experiments and compare its runs",
        description="Run every run of EXPERIMENT (the paper's settings of a figure, literally, "
                    "plus kazakami's defaults in each domain) into OUT/runs and write the "
                    "comparison into OUT/report. Finished runs are reused and stopped ones "
                    "resumed, so the same command continues a stopped experiment.")
    experiment.add_argument("experiment", metavar="EXPERIMENT", help="fig9 or fig8")
    experiment.add_argument("-o", "--output", metavar="OUT",
                            help="experiment folder (default experiments/NAME[-rF])")
    experiment.add_argument("--resolution", type=float, metavar="F",
                            help="coarser runs, 0 < F <= 1 (as for 'run')")
    experiment.add_argument("--jobs", type=int, default=1, metavar="N",
                            help="runs in parallel processes (numba threads split among them)")
    experiment.add_argument("--duration", type=float, metavar="T",
                            help="simulated seconds of every run (default: the paper's)")
    experiment.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE",
                            help="override a key in every run's scene; repeatable")
    experiment.add_argument("--no-sheets", action="store_true",
                            help="skip the contact sheets in the report")
    experiment.add_argument("-q", "--quiet", action="store_true", help="no progress bars")
    experiment.set_defaults(func=cmd_experiment)

    export = sub.add_parser(
        "export", help="export a run for Blender, Houdini or ParaView (USD, VDB, PLY, VTK)",
        description="Export the frames of RUN: --format usd (one .usdc of time-sampled points), "
                    "vdb (one OpenVDB volume per frame: density, temperature, velocity), ply "
                    "(one point file per frame) or vtk (.vtp per frame and a .pvd collection). "
                    "Needs pip install 'kazakami[export]'. Steps for each tool: docs/export.md.")
    export.add_argument("run", metavar="RUN", help="a run folder written by 'kazakami run'")
    export.add_argument("--format", metavar="FORMAT", help="usd, vdb, ply or vtk")
    export.add_argument("--frames", metavar="SPEC",
                        help="frame numbers N and ranges A:B[:S], B excluded (default: all)")
    export.add_argument("-o", "--output", metavar="DIR", help="output folder (default RUN/export)")
    export.add_argument("--air", action="store_true",
                        help="also the air particles, in the frames that hold them (usd, ply, "
                             "vtk; [output] air_every)")
    export.add_argument("--voxel-size", type=float, metavar="H",
                        help="vdb voxel edge (default the run's [render] voxel_size)")
    export.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    export.set_defaults(func=cmd_export)

    try:
        from .render.commands import register
    except ImportError:  # pragma: no cover
        register = None
    if register is not None:
        register(sub)
    from .analysis.commands import register as register_compare
    register_compare(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: 2 on bad flags, 0 on --help
        return int(exc.code or 0)
    if not getattr(args, "func", None):
        parser.print_help()
        return BAD_INPUT
    return args.func(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
