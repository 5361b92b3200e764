"""Which lateral source carries the flame across the Fig. 9 box? (docs/reproduction.md, "Fig. 9:
a flame that crosses to side 2"; issue 25).

Each variant is a list of `--set` overrides on a scene (default `fig9-far`, the far-boundary
reference); the runs go to `OUT/runs/NAME` through `kazakami.experiment`'s `run_plan`, so a
second call reuses finished runs and resumes stopped ones. Then `fig9_crossing` measures each:
front and visible share at the paper's frames, when the front passes x = 49.8, the longest
stall.

    python studies/fig9_sources.py -o OUT [--resolution 0.3] [--scene fig9-far] [--only A,B]
    python studies/fig9_sources.py --list
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from kazakami.experiment.execute import run_plan
from kazakami.scene import load_scene

sys.path.insert(0, str(Path(__file__).parent))
from fig9_crossing import measure, row

E = "explosion[0]."
JET = [f'{E}drive="jet"']
#: The 1-s puff of a71bc76, which every variant starts from: the built-in Fig. 9 scenes carry
#: the jet since 385c26a, so the variants name the puff's keys rather than inherit them.
PUFF = [f'{E}mode="ignite"', f'{E}drive="flames"', f"{E}radius=1.5", f"{E}duration=1.0",
        f"{E}velocity=[10.0, 0.0, 0.0]", 'model.t_max="source"']

#: name -> overrides on PUFF (`ignite`, 1 s, speed 10, 1800 K, radius 1.5, 50,000 flames);
#: every variant keeps the count and the model constants.
VARIANTS = {
    "puff": [],
    "puff-current": ['model.t_max="current"'],
    "jet8": [*JET, f"{E}duration=8"],
    "jet8-current": [*JET, f"{E}duration=8", 'model.t_max="current"'],
    "jet8-900K": [*JET, f"{E}duration=8", f"{E}temperature=900"],
    "jet8-900K-current": [*JET, f"{E}duration=8", f"{E}temperature=900",
                          'model.t_max="current"'],
    "jet8-600K-u11-current": [*JET, f"{E}duration=8", f"{E}temperature=600",
                              f"{E}velocity=[11.0, 0.0, 0.0]", 'model.t_max="current"'],
    "jet8-u15-current": [*JET, f"{E}duration=8", f"{E}velocity=[15.0, 0.0, 0.0]",
                         'model.t_max="current"'],
    "jet8-r3-current": [*JET, f"{E}duration=8", f"{E}radius=3.0", 'model.t_max="current"'],
    "jet8-r3-u11-current": [*JET, f"{E}duration=8", f"{E}radius=3.0",
                            f"{E}velocity=[11.0, 0.0, 0.0]", 'model.t_max="current"'],
    "jet8-r3-u11": [*JET, f"{E}duration=8", f"{E}radius=3.0", f"{E}velocity=[11.0, 0.0, 0.0]"],
    "insert-jet8-r3-u11-current": [*JET, f'{E}mode="insert"', f"{E}duration=8",
                                   f"{E}radius=3.0", f"{E}velocity=[11.0, 0.0, 0.0]",
                                   'model.t_max="current"'],
    "ignite8-u20-current": [f"{E}duration=8", f"{E}velocity=[20.0, 0.0, 0.0]",
                            'model.t_max="current"'],
    "insert8-u20-current": [f'{E}mode="insert"', f"{E}duration=8",
                            f"{E}velocity=[20.0, 0.0, 0.0]", 'model.t_max="current"'],
    "ignite8-u25-current": [f"{E}duration=8", f"{E}velocity=[25.0, 0.0, 0.0]",
                            'model.t_max="current"'],
    "insert8-u25-current": [f'{E}mode="insert"', f"{E}duration=8",
                            f"{E}velocity=[25.0, 0.0, 0.0]", 'model.t_max="current"'],
    "insert-jet8-r3-u20-current": [*JET, f'{E}mode="insert"', f"{E}duration=8",
                                   f"{E}radius=3.0", f"{E}velocity=[20.0, 0.0, 0.0]",
                                   'model.t_max="current"'],
    "insert-jet8-r3-u15-current": [*JET, f'{E}mode="insert"', f"{E}duration=8",
                                   f"{E}radius=3.0", f"{E}velocity=[15.0, 0.0, 0.0]",
                                   'model.t_max="current"'],
    "insert9-u25-current": [f'{E}mode="insert"', f"{E}duration=9",
                            f"{E}velocity=[25.0, 0.0, 0.0]", 'model.t_max="current"'],
}

#: The two readings of the model that the paper's garbled equations leave open (a study only;
#: the defaults keep SPEC §3): the viscosity without the division by the particle mass
#: (a relaxation at c_vis = 0.1 per second instead of c_vis / m = 4), and every term as an
#: acceleration instead of a force / m (c_int and c_vis times m_air: sound speed 1.8, not 11.5).
#: Both are a scaling of the constants, applied before `--resolution` scales them.
NO_MASS_VISCOSITY = ["model.c_vis=0.0025"]
AS_ACCELERATIONS = ["model.c_vis=0.0025", "model.c_int=0.375"]
VARIANTS |= {
    "puff-vis": NO_MASS_VISCOSITY,
    "jet8-vis-current": [*VARIANTS["jet8-current"], *NO_MASS_VISCOSITY],
    "insert8-vis-current": [f'{E}mode="insert"', f"{E}duration=8", 'model.t_max="current"',
                            *NO_MASS_VISCOSITY],
    "puff-accel": AS_ACCELERATIONS,
    "ignite5-accel-current": [f"{E}duration=5", 'model.t_max="current"', *AS_ACCELERATIONS],
    "ignite8-accel-current": [f"{E}duration=8", 'model.t_max="current"', *AS_ACCELERATIONS],
    "jet8-accel-current": [*VARIANTS["jet8-current"], *AS_ACCELERATIONS],
}

#: Controls on the chosen source (the built-in scenes' since 385c26a): constants that should
#: change little.
VARIANTS |= {
    f"insert-jet8-r3-u20-current-{name}": [*VARIANTS["insert-jet8-r3-u20-current"], override]
    for name, override in (("cvis0.2", "model.c_vis=0.2"), ("ccon1", "model.c_con=1.0"),
                           ("mps", 'model.weight="mps"'))
}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--output", type=Path)
    ap.add_argument("--scene", default="fig9-far")
    ap.add_argument("--resolution", type=float, default=0.3)
    ap.add_argument("--only", help="comma-separated variant names (default: all)")
    ap.add_argument("--extra", action="append", default=[],
                    help="NAME=OVERRIDE;OVERRIDE...: a variant not in the list")
    ap.add_argument("--list", action="store_true")
    args = ap.parse_args(argv)
    variants = dict(VARIANTS)
    for spec in args.extra:
        name, _, overrides = spec.partition("=")
        variants[name] = [o for o in overrides.split(";") if o]
    if args.list:
        for name, overrides in variants.items():
            print(name, " ".join(f"--set '{o}'" for o in [*PUFF, *overrides]))
        return
    if args.output is None:
        ap.error("-o OUT is required")
    names = args.only.split(",") if args.only else list(variants)
    scenes = {n: load_scene(args.scene, overrides=[*PUFF, *variants[n]],
                            resolution=args.resolution) for n in names}
    manifest = {"study": "fig9_sources", "scene": args.scene, "resolution": args.resolution,
                "variants": {n: variants[n] for n in names}}
    result = run_plan(args.output, "study.json", manifest, scenes, fixed=["scene", "resolution"])
    for folder in result.folders:
        print(row(measure(folder), (5, 20, 100, 160, 200, 300)), flush=True)


if __name__ == "__main__":
    main()
