"""Coarser previews of a scene: `--resolution f` (0 < f <= 1).

A factor `f` makes every particle `1/f^3` times heavier, so that radius and lattice spacing
grow by `1/f` and the particle count falls by about `f^3`. The rest is scaled so that the
dimensionless numbers the flow depends on stay as they are wherever they can (SPEC §3;
`docs/history/reproduction.md` measures how well a preview predicts the full run):

- `air.mass` and every explosion's `mass` times `f^-3`; explosion `count` times `f^3`
  (rounded, at least 1): the same mass and volume of flame;
- `model.c_int` times `f^-2`: the sound speed `s sqrt(c_int / ((r_i + r_j) m))` is kept, so
  the Mach numbers of the explosion, the inflow and any wind are those of the full run (speeds
  are not scaled), and so is the ratio of a new flame's overlap energy to its kinetic energy;
- `model.c_vis` times `f^-1`: the viscosity is a relaxation of velocity differences between
  neighbours at the rate `c_vis / m`, which diffuses momentum like `(c_vis / m) s^2`; keeping
  that kinematic viscosity keeps the Reynolds number;
- `model.c_con` times `f^2`: conduction diffuses heat like `c_con s^2`, kept likewise;
- buoyancy, radiation, positions and lengths in length units (domain, explosion ball), times
  and speeds are not scaled.

What cannot be kept: a preview has `f` times fewer particles across every length, so the
emission ball, the gaps to the faces and the domain are fewer spacings wide, and what is
measured in particle radii (the upwind rule's `c_near`, the inflow lifecycle from `d_b = -r` to
`r`, the wall support) is `1/f` times thicker in length units. The rounded domain can differ
slightly, since it holds whole spacings (`kazakami info --resolution f` shows it).
"""

from __future__ import annotations

from .errors import SceneError
from .schema import Scene

# exponents of f in the scaling of the model's constants (see the module docstring)
SCALING = {"mass": -3, "count": 3, "c_int": -2, "c_vis": -1, "c_con": 2}


def at_resolution(scene: Scene, f: float) -> Scene:
    """`scene` coarsened by the factor `f` (see the module docstring); `f = 1` returns it."""
    try:
        f = float(f)
    except (TypeError, ValueError):
        raise SceneError([f"--resolution: expected a number in (0, 1], got {f!r}"],
                         "command line") from None
    if not 0.0 < f <= 1.0:
        raise SceneError([f"--resolution: expected a number in (0, 1], got {f}"], "command line")
    if f == 1.0:
        return scene
    x = {k: f**e for k, e in SCALING.items()}
    explosions = [e.model_copy(update={"mass": e.mass * x["mass"],
                                       "count": max(1, round(e.count * x["count"]))})
                  for e in scene.explosion]
    note = (f"resolution {f:g}: particle mass x{x['mass']:g}, flame counts x{x['count']:g}, "
            f"c_int x{x['c_int']:g}, c_vis x{x['c_vis']:g}, c_con x{x['c_con']:g}")
    desc = scene.scene.description
    info = scene.scene.model_copy(
        update={"description": f"{desc} [{note}]" if desc else f"[{note}]"})
    m = scene.model
    return scene.model_copy(update={
        "scene": info,
        "air": scene.air.model_copy(update={"mass": scene.air.mass * x["mass"]}),
        "model": m.model_copy(update={"c_int": m.c_int * x["c_int"], "c_vis": m.c_vis * x["c_vis"],
                                      "c_con": m.c_con * x["c_con"]}),
        "explosion": explosions,
    })
