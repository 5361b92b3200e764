"""Coarser previews of a scene: `--resolution f` (0 < f <= 1).

A factor `f` makes every particle `1/f^3` times heavier, so that radius and lattice spacing
grow by `1/f` and the particle count falls by about `f^3`:

- `air.mass` and every explosion's `mass` times `1/f^3`; explosion `count` times `f^3`
  (rounded, at least 1);
- `model.c_int` and `model.c_vis` times `1/f^3`, so that the repulsion and viscous
  accelerations (force over mass) at a given configuration in units of the radius are
  unchanged; buoyancy, conduction and radiation do not depend on the mass.

Caveats: a preview is not the same flow at lower cost. Lengths measured in particle radii
(the emission ball, the distance from an explosion to a face, the domain) shrink by `f`; the
speed of sound of the lattice grows by `f^(-1/2)` (SPEC §6: `s sqrt(c_int / ((r_i + r_j) m))`);
the adaptive step grows with the radius, so fewer steps are taken; and the rounded domain can
differ slightly, since it holds whole spacings (`kazakami info --resolution f` shows it).
"""

from __future__ import annotations

from .schema import Scene


def at_resolution(scene: Scene, f: float) -> Scene:
    """`scene` coarsened by the factor `f` (see the module docstring); `f = 1` returns it."""
    from .loader import SceneError

    try:
        f = float(f)
    except (TypeError, ValueError):
        raise SceneError([f"--resolution: expected a number in (0, 1], got {f!r}"],
                         "command line") from None
    if not 0.0 < f <= 1.0:
        raise SceneError([f"--resolution: expected a number in (0, 1], got {f}"], "command line")
    if f == 1.0:
        return scene
    heavier = f ** -3
    explosions = [e.model_copy(update={"mass": e.mass * heavier,
                                       "count": max(1, round(e.count * f ** 3))})
                  for e in scene.explosion]
    note = f"resolution {f:g}: air and flame mass x{heavier:g}, flame counts x{f ** 3:g}"
    info = scene.scene.model_copy(update={
        "description": (f"{scene.scene.description} [{note}]" if scene.scene.description
                        else f"[{note}]")})
    return scene.model_copy(update={
        "scene": info,
        "air": scene.air.model_copy(update={"mass": scene.air.mass * heavier}),
        "model": scene.model.model_copy(update={"c_int": scene.model.c_int * heavier,
                                                "c_vis": scene.model.c_vis * heavier}),
        "explosion": explosions,
    })
