"""The `kazakami` command line: thin commands over the Python API.

Exit status: 0 on success, 2 on bad input (scene, flags, output folder, size guards), 1 when a
run fails (an I/O error, a blow-up), 130 when stopped by Ctrl-C and 143 by SIGTERM (a run
writes a checkpoint first). Every failure is answered in one line each (`cli_errors`), never a
traceback. Heavy modules are imported inside the commands, so that a Ctrl-C at start-up is
answered too.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

from . import __version__
from .cli_errors import BAD_INPUT, FAILURE, BadInput, answer, error

INTERRUPTED, TERMINATED = 130, 143  # stopped by Ctrl-C, by SIGTERM


def _load(args) -> object:
    from .scene import load_scene

    overrides = list(args.set or [])
    if getattr(args, "duration", None) is not None:
        overrides.append(f"scene.duration={args.duration!r}")
    resolution = getattr(args, "resolution", None)
    return load_scene(args.scene, overrides=overrides,
                      resolution=1.0 if resolution is None else resolution)


# ----------------------------------------------------------------------------- commands
def cmd_run(args) -> int:
    from .runner import resume_simulation, run_scene

    if args.resume:
        if args.scene or args.set or args.duration is not None or args.resolution is not None:
            return error("--resume OUT takes no SCENE, --set, --duration or --resolution: "
                          "the run continues with its own scene.toml", BAD_INPUT)
        out = Path(args.resume)
        print(f"resuming {out}", file=sys.stderr)
        sim, summary = resume_simulation(
            out, progress=not args.quiet,
            check=None if args.no_size_check else (lambda s: _check_size(s, out)))
    else:
        if not args.scene:
            return error("run needs a SCENE (a .toml path or a built-in name; see "
                          "'kazakami scenes') or --resume OUT", BAD_INPUT)
        scene = _load(args)
        out = Path(args.output or Path("runs") / scene.scene.name)
        _refuse_own_scene_file(args.scene, out)
        if not args.no_size_check:
            _check_size(scene, out)
        sim, summary = run_scene(scene, out, force=args.force, progress=not args.quiet,
                                 on_settled=_print_settle)
    c = sim.counts()
    print(f"{'stopped' if summary.interrupted else 'finished'}: {summary.frames} frames, "
          f"{summary.steps} steps in {summary.wall_time:.1f} s; air {c['n_air']}, flame "
          f"{c['n_flame']}, pending {c['n_pending']} -> {out}")
    if summary.interrupted:
        print(f"continue with: kazakami run --resume {out}")
        return TERMINATED if summary.stopped_by == "SIGTERM" else INTERRUPTED
    return 0


def _refuse_own_scene_file(source: str, out: Path) -> None:
    """A run writes the resolved scene to OUT/scene.toml: never over the scene file it runs."""
    target = out / "scene.toml"
    if Path(source).is_file() and target.exists() and os.path.samefile(source, target):
        raise BadInput(f"-o {out}: the run would write its resolved scene over {source}, the "
                       "scene file it runs; choose another -o folder, or copy the scene file "
                       "out of it first")


def _check_size(scene, out: Path) -> None:
    from .simulation import frame_count
    from .size_guard import check_run

    info = scene_info(scene)
    check_run(scene, out, info["air"] + info["wall"] + info["flame"], frame_count(scene) + 1)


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
    from .size_guard import BYTES_PER_PARTICLE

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
    info = scene_info(_load(args))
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
    from .scene import builtin_names, load_scene
    from .scene.paper import TABLE1_RUNS

    print("built-in scenes (kazakami's defaults: settled atmosphere, farfield upwind inflow):")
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
    args.no_size_check = False
    args.output = args.output or "runs/demo"
    status = cmd_run(args)
    if status != 0 or args.no_render:
        return status
    try:
        from .render import render_run
    except ImportError as exc:  # pragma: no cover - the renderer ships with the package
        return error(f"renderer unavailable: {exc}", FAILURE)
    render_run(Path(args.output), progress=not args.quiet)
    print(f"movie: {Path(args.output) / 'movie.mp4'}")
    return 0


def _run_many(what: str, work) -> int:
    """Run `work()` (runs on an executor, then a report) and map what can go wrong to an exit
    status: 2 bad input, 1 failed runs or report, 130 Ctrl-C (the same command continues)."""
    from .analysis.errors import AnalysisError
    from .executor import ExecutorError
    from .experiment import ExperimentError
    from .experiment.execute import ExperimentInterrupted, RunsFailed
    from .experiment.sweep import SweepError
    from .io.output_folder import OutputFolderError
    from .scene import SceneError

    try:
        report = work()
    except (SceneError, ExperimentError, OutputFolderError, ExecutorError, SweepError) as exc:
        return error(str(exc), BAD_INPUT)
    except ExperimentInterrupted as exc:
        print(f"kazakami: {what} stopped ({exc}); run the same command to continue",
              file=sys.stderr)
        return INTERRUPTED
    except RunsFailed as exc:
        return error(str(exc), FAILURE)
    except AnalysisError as exc:  # the runs are ours: a report that cannot be made is a failure
        return error(f"{what} report: {exc}", FAILURE)
    print(f"report: {report}")
    return 0


def _overrides(args) -> list[str]:
    overrides = list(args.set or [])
    if args.duration is not None:
        overrides.append(f"scene.duration={args.duration}")
    return overrides


def cmd_experiment(args) -> int:
    from .executor import executor_from_args
    from .experiment import plan_for, run_experiment
    from .experiment.report import write_experiment_report

    try:
        plan = plan_for(args.experiment)
    except KeyError as exc:
        return error(exc.args[0], BAD_INPUT)
    resolution = 1.0 if args.resolution is None else args.resolution
    out = Path(args.output or Path("experiments") / (
        plan.name if resolution == 1.0 else f"{plan.name}-r{resolution:g}"))

    def work():
        result = run_experiment(plan, out, resolution=resolution,
                                executor=executor_from_args(args), overrides=_overrides(args),
                                progress=not args.quiet)
        print(result.summary(), file=sys.stderr)
        return write_experiment_report(plan, result.folders, out / "report",
                                       resolution=resolution, sheets=not args.no_sheets)

    return _run_many("experiment", work)


def cmd_sweep(args) -> int:
    from .analysis.errors import AnalysisError
    from .analysis.report import check_report_dir
    from .analysis.runs import read_run
    from .executor import executor_from_args
    from .experiment.sweep import SweepError, plan_sweep, run_sweep, write_sweep_report

    def work():
        executor = executor_from_args(args)
        sweep = plan_sweep(args.scene, args.vary or [], seeds=args.seeds,
                           overrides=_overrides(args),
                           resolution=1.0 if args.resolution is None else args.resolution)
        out = Path(args.output or Path("sweeps") / sweep.name)
        try:  # before the runs, not after them
            check_report_dir(out / "report")
            if args.reference:
                read_run(Path(args.reference), "--reference", False)
        except AnalysisError as exc:
            raise SweepError(str(exc)) from None
        result = run_sweep(sweep, out, executor=executor, progress=not args.quiet)
        print(result.summary(), file=sys.stderr)
        return write_sweep_report(sweep, result, out / "report", reference=args.reference,
                                  sheets=not args.no_sheets, progress=not args.quiet)

    return _run_many("sweep", work)


# ----------------------------------------------------------------------------- flag values
def _number(text: str, what: str, valid, hint: str) -> float:
    """A finite number from a flag, or an argparse error naming what is valid."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and valid(value)):
        raise argparse.ArgumentTypeError(f"{text!r} is not {what}; valid: {hint}")
    return value


def _seconds(text: str) -> float:
    return _number(text, "a duration", lambda v: v > 0, "a number of seconds > 0")


def _resolution(text: str) -> float:
    return _number(text, "a resolution", lambda v: 0 < v <= 1, "a number F with 0 < F <= 1")


def _jobs(text: str) -> int:
    if not text.strip().isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of jobs; valid: a whole "
                                         "number >= 1")
    return int(text)


class _Parser(argparse.ArgumentParser):
    """argparse answering bad flags in the one-line form of every other error."""

    def error(self, message: str):
        self.exit(BAD_INPUT, f"kazakami: error: {message} (see '{self.prog} --help')\n")


def cmd_export(args) -> int:
    from .export import ExportError, MissingLibrary, export_run

    try:
        paths = export_run(args.run, args.format, frames=args.frames, output=args.output,
                           air=args.air, voxel_size=args.voxel_size, progress=not args.quiet)
    except MissingLibrary as exc:
        return error(str(exc), FAILURE)
    except ExportError as exc:
        return error(str(exc), BAD_INPUT)
    except OSError as exc:
        return error(f"export failed: {exc}", FAILURE)
    print(f"wrote {len(paths)} file{'s' * (len(paths) != 1)} into {paths[0].parent}")
    return 0


# ----------------------------------------------------------------------------- parser
def _add_scene_args(p: argparse.ArgumentParser, scene_required: bool = True) -> None:
    p.add_argument("scene", nargs=None if scene_required else "?", metavar="SCENE",
                   help="a scene file (.toml) or a built-in scene name ('kazakami scenes')")
    p.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE",
                   help="override a scene key (TOML value syntax), e.g. --set scene.duration=2 "
                        "or --set 'explosion[0].count=500'; repeatable")
    p.add_argument("--resolution", type=_resolution, metavar="F",
                   help="coarser preview, 0 < F <= 1: particles 1/F^3 heavier (radius and "
                        "spacing x 1/F), flame counts x F^3; c_int x 1/F^2, c_vis x 1/F, c_con "
                        "x F^2 keep the sound speed, viscosity and conduction "
                        "(docs/reproduction.md)")


def build_parser() -> argparse.ArgumentParser:
    from .executor import add_executor_args

    parser = _Parser(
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
    run.add_argument("--duration", type=_seconds, metavar="T", help="simulated seconds "
                     "(overrides scene.duration)")
    run.add_argument("--resume", metavar="OUT", help="continue the stopped run in OUT")
    run.add_argument("--force", action="store_true",
                     help="replace a run already in OUT (it is moved aside, and deleted once the "
                          "new run has written its first frame; put back if the new run fails "
                          "or is stopped before)")
    run.add_argument("--no-size-check", action="store_true",
                     help="run even when the memory or disk estimate exceeds what is available")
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
    experiment.add_argument("--resolution", type=_resolution, metavar="F",
                            help="coarser runs, 0 < F <= 1 (as for 'run')")
    experiment.add_argument("--duration", type=_seconds, metavar="T",
                            help="simulated seconds of every run (default: the paper's)")
    experiment.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE",
                            help="override a key in every run's scene; repeatable")
    experiment.add_argument("--no-sheets", action="store_true",
                            help="skip the contact sheets in the report")
    experiment.add_argument("-q", "--quiet", action="store_true", help="no progress bars")
    add_executor_args(experiment)
    experiment.set_defaults(func=cmd_experiment)

    sweep = sub.add_parser(
        "sweep", help="run a grid of scene overrides over seeds and compare the runs",
        description="Run SCENE once for every combination of the --vary values and every seed "
                    "into OUT/runs (ordinary run folders), then compare them into OUT/report: "
                    "the 'kazakami compare' report, with one row per combination (mean and "
                    "spread over the seeds) appended and written as sweep.csv. Finished runs "
                    "are reused and stopped ones resumed, so a second call runs only what is "
                    "new (more values, more seeds).",
        epilog="example: kazakami sweep fig9a --vary boundary.upwind.c_near=2,3,4 "
               "--vary boundary.upwind.v_min=0.5,1 --seeds 3 --resolution 0.4 --dask 4")
    _add_scene_args(sweep)
    sweep.add_argument("--vary", action="append", metavar="KEY=V1,V2,...",
                       help="a scene key and its values (TOML syntax, as for --set; commas "
                            "inside [...] do not split); repeatable: the grid of all "
                            "combinations")
    sweep.add_argument("--seeds", type=int, default=1, metavar="N",
                       help="runs per combination: the scene's seed and the N-1 next ones "
                            "(default 1)")
    sweep.add_argument("-o", "--output", metavar="OUT", help="sweep folder (default "
                       "sweeps/NAME)")
    sweep.add_argument("--duration", type=_seconds, metavar="T",
                       help="simulated seconds of every run (overrides scene.duration)")
    sweep.add_argument("--reference", metavar="RUN",
                       help="a finished run folder to measure the discrepancy from (e.g. a "
                            "large fixed-inflow domain); without it the table has none")
    sweep.add_argument("--no-sheets", action="store_true",
                       help="skip the contact sheet in the report")
    sweep.add_argument("-q", "--quiet", action="store_true", help="no progress bars")
    add_executor_args(sweep)
    sweep.set_defaults(func=cmd_sweep)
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
    export.add_argument("--voxel-size", metavar="H",
                        type=lambda t: _number(t, "a voxel size", lambda v: v > 0, "a length > 0"),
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
    from .blender.commands import register as register_blender
    register_blender(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one command; every failure is answered in one line and an exit status."""
    import signal

    from .interrupts import exit_status, install, interruption

    try:
        previous = install()
    except ValueError:  # not the main thread (an embedding application): signals stay its own
        previous = {}
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if not getattr(args, "func", None):
            parser.print_help()
            return BAD_INPUT
        return args.func(args)
    except SystemExit as exc:  # argparse: 2 on bad flags, 0 on --help
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else BAD_INPUT)
    except Exception as exc:
        stop = interruption(exc)
        return answer(exc) if stop is None else _stopped(exit_status(stop))
    except KeyboardInterrupt as stop:
        return _stopped(exit_status(stop))
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def _stopped(status: int) -> int:
    print(f"kazakami: stopped by {'SIGTERM' if status == TERMINATED else 'Ctrl-C'}",
          file=sys.stderr)
    return status


def entry() -> None:
    """The `kazakami` program: `main()`, then an exit that a late signal cannot turn into a
    traceback or another status (a second Ctrl-C often lands while Python shuts down).

    A signal's Python handler runs between any two statements, so the signals are ignored
    inside the same `try` that catches them: a `KeyboardInterrupt` that escaped here would end
    the process by SIGINT (status -2) instead of 130."""
    import signal

    from .interrupts import exit_status

    status = None
    while True:
        try:
            if status is None:
                status = main()
            for s in (signal.SIGINT, signal.SIGTERM):
                signal.signal(s, signal.SIG_IGN)
            break
        except KeyboardInterrupt as stop:  # landed after main's own handlers were restored
            if status is None:
                status = exit_status(stop)
    _leave(status)


def _leave(status: int) -> None:
    """Exit with `status`. A stop (130, 143) leaves by `os._exit` after the exit handlers:
    under `python -m`, CPython ends the process by SIGINT whatever the status once a Ctrl-C
    has passed through a C-level `PyRun_*` evaluation, even one caught later
    (docs/robustness.md)."""
    import atexit

    from .interrupts import STATUS

    if status in STATUS.values():
        atexit._run_exitfuncs()
        for stream in (sys.stdout, sys.stderr):
            stream.flush()
        os._exit(status)
    sys.exit(status)


if __name__ == "__main__":  # pragma: no cover
    entry()
