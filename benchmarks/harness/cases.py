"""The cases of the scaling series (`scaling.py`, `scaling_interleaved.py`) and of the reference
comparison: fig9a's domain scaled to a particle count, and explosions that emit fig9a's flames
per second per particle."""

from __future__ import annotations

import math
import re

# fig9a: 180 x 72 x 72 lattice cells, 964,549 particles; lateral explosion of 50,000 flames in 1 s
FIG9A_CELLS = (180, 72, 72)
FIG9A_PARTICLES = 964_549
FIG9A_FLAMES_PER_S = 50_000
FLAME_SHARE = 3000 / FIG9A_PARTICLES  # step_throughput's emission case: 3,000 flames in fig9a
DEFAULT_CASES = "100k,300k,1M,fig11"
SPREAD_TARGET = 1.25


def lattice_spacing(k=0.003, mass=0.025, temperature=288.0, spacing_factor=0.8) -> float:
    """`2 r_air c_dis` of the default air (kazakami.lattice)."""
    r = (3.0 * k * mass * temperature / (4.0 * math.pi)) ** (1.0 / 3.0)
    return 2.0 * r * spacing_factor


def fig9a_sized(n_air: int) -> dict:
    """fig9a's domain at its 2.5 : 1 : 1 aspect with about `n_air` air particles (upwind
    setting: walls only at y-). Returns the overrides, the lattice cells and the counts."""
    s = lattice_spacing()
    best = None
    for cy in range(4, 1000):
        cx = max(1, round(2.5 * cy))
        air = (cx + 1) * cy * (cy + 1)  # (cx+1)(cy+1)(cz+1) positions minus the y- wall plane
        if best is None or abs(air - n_air) < abs(best[1] - n_air):
            best = ((cx, cy, cy), air)
        if air > 2 * n_air:
            break
    cells, air = best
    size = [c * s for c in cells]
    wall = (cells[0] + 1) * (cells[2] + 1)
    x, y = min(8.0, 0.4 * size[0]), min(3.0, 0.35 * size[1])  # fig9a's where it fits
    radius = min(1.5, 0.5 * y)
    overrides = ["domain.size=[{:.6f}, {:.6f}, {:.6f}]".format(*size),
                 f"explosion[0].position=[{x:.6f}, {y:.6f}, {0.5 * size[2]:.6f}]",
                 f"explosion[0].radius={radius:.6f}"]
    return {"overrides": overrides, "cells": cells, "n_air": air, "n_wall": wall,
            "particles": air + wall}


def parse_size(name: str) -> int | None:
    """'100k' -> 100000, '1.5M' -> 1500000, '250000' -> 250000; None if not a size."""
    m = re.fullmatch(r"(\d+(?:\.\d+)?)([kKmM]?)", name)
    if not m:
        return None
    mult = {"": 1, "k": 1_000, "m": 1_000_000}[m.group(2).lower()]
    return round(float(m.group(1)) * mult)


def case_spec(name: str, scene_emission: bool = False) -> dict:
    """Scene, overrides and particle count of a case: 'fig11', '1M' (fig9a as it is) or a
    size ('100k') for a scaled fig9a domain."""
    if name == "fig11":
        spec = {"scene": "fig11", "overrides": [], "particles": 2_560_410 + 15_805}
    elif name in ("1M", "fig9a"):
        spec = {"scene": "fig9a", "overrides": [], "particles": FIG9A_PARTICLES}
    else:
        n = parse_size(name)
        if n is None:
            raise SystemExit(f"unknown case {name!r}: fig11, 1M or a size such as 100k")
        spec = {"scene": "fig9a", **fig9a_sized(n)}
        spec["overrides"] = list(spec["overrides"])
    spec["name"] = name
    if not scene_emission:
        spec["overrides"] += emission_overrides(spec["scene"], spec["overrides"],
                                                spec["particles"])
        spec["flames_first"] = max(1, round(FLAME_SHARE * spec["particles"]))
    return spec


def emission_overrides(scene: str, overrides: list[str], particles: int) -> list[str]:
    """Counts for the explosions that emit from the start, so that together they emit fig9a's
    flames per second per particle (shared in proportion to their own rates)."""
    from kazakami.scene import load_scene

    sc = load_scene(scene, overrides=['air.settle="none"', *overrides])
    first = min((e.start for e in sc.explosion), default=0.0)
    now = [(i, e) for i, e in enumerate(sc.explosion) if e.start <= first + 1e-9]
    rates = [e.count / e.duration for _, e in now]
    target = FIG9A_FLAMES_PER_S * particles / FIG9A_PARTICLES  # flames per second
    return [f"explosion[{i}].count={max(1, round(target * r / sum(rates) * e.duration))}"
            for (i, e), r in zip(now, rates)]
