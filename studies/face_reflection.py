"""How much of a sound pulse an open face sends back: walls, plain outflow, and the farfield
rule's face impedance.

A tube along x (`--length` x `--width` x `--width`, periodic in y and z, so the pulse is a
plane wave), settled air at rest, and a slab of it around the middle (`--slab` wide) started
at `u_x = --amplitude`. The slab splits into two plane waves that run to the x- and x+ faces.
A face that answered as the outside air would (non-reflecting) would let them leave, and the
tube would keep neither their energy nor their momentum. A fixed-pressure face sends them back
as rarefactions (momentum kept), a wall sends them back with their velocity reversed (momentum
reversed). Each face kind is measured when the waves have run `--after` crossing times past
the faces, against the same pulse in a tube three times as long whose faces it has not reached
(the viscous loss alone):

- `E kept`: the air's kinetic energy against the long tube's (1: all reflected);
- `P/P0`: its x-momentum against the start (+1: as a fixed pressure, -1: as a wall, 0: gone);
- the sound speed from the time the pulse reaches x+, against `s sqrt(c_int / (2 r m))`.

    python studies/face_reflection.py
    python studies/face_reflection.py --faces outflow,1,3 --amplitude 2

Backs docs/model.md, "Boundaries (§4, §5)", and docs/history/upwind.md, "The face impedance
integrated exactly, and its factor" and "A fixed-pressure open face".
"""

from __future__ import annotations

import argparse

import numpy as np
from study_plan import harness

SIDES = dict.fromkeys(("y-", "y+", "z-", "z+"), "periodic")


def scene_for(length: float, width: float, faces: str, seed: int):
    """The tube; `faces` is "wall", "outflow" or an impedance factor for farfield upwind faces."""
    from kazakami.scene import validate_scene

    upwind = {}
    if faces in ("wall", "outflow"):
        face = faces
    else:
        face = {"type": "outflow", "inflow": "upwind"}
        upwind = {"variant": "farfield", "impedance": float(faces)}
    return validate_scene({
        "domain": {"size": [length, width, width]},
        "boundary": {"x-": face, "x+": face, **SIDES, "upwind": upwind},
        "model": {"c_buo": 0.0},
        "scene": {"duration": 1e9, "seed": seed},
    })


def lattice_sound_speed(scene) -> float:
    """`s sqrt(c_int / (2 r m))` of the scene's lattice, without building a simulation."""
    from kazakami.lattice import lattice_for
    from kazakami.stability import sound_speed

    lat = lattice_for(scene)
    return sound_speed(lat.spacing, scene.model.c_int, lat.r_air, scene.air.mass)


def measure(length: float, width: float, faces: str, amplitude: float, slab: float,
            until: float, seed: int) -> dict:
    """Run the tube to `until` seconds: energy and x-momentum against the start, the sound
    speed measured and the lattice's."""
    from kazakami.particles import AIR
    from kazakami.simulation import Simulation

    sim = Simulation(scene_for(length, width, faces, seed))
    p = sim.particles
    c_lattice = lattice_sound_speed(sim.scene)
    mid = 0.5 * sim.box[0]
    pulse = (p.kind[: p.n] == AIR) & (np.abs(p.position[: p.n, 0] - mid) < 0.5 * slab)
    p.velocity[: p.n][pulse, 0] = amplitude

    def state():
        air = (p.kind[: p.n] == AIR) & ~p.pending[: p.n]
        m, u = p.mass[: p.n][air], p.velocity[: p.n][air]
        return 0.5 * float((m * (u ** 2).sum(1)).sum()), float((m * u[:, 0]).sum())

    E0, P0 = state()
    arrival = None
    while sim.time < until:
        sim.step()
        if arrival is None:
            near = (p.kind[: p.n] == AIR) & (p.position[: p.n, 0] > sim.box[0] - 1.0)
            if np.abs(p.velocity[: p.n][near, 0]).mean() > 0.1 * amplitude:
                arrival = sim.time
    E, P = state()
    return dict(E=E / E0, P=P / P0, c_lattice=c_lattice, steps=sim.step_index,
                c_measured=(mid - 0.5 * slab - 1.0) / arrival if arrival else float("nan"))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--faces", default="wall,outflow,0,1,2,3",
                    help="comma-separated: wall, outflow, or a farfield impedance factor")
    ap.add_argument("--length", type=float, default=30.0)
    ap.add_argument("--width", type=float, default=3.0)
    ap.add_argument("--amplitude", type=float, default=0.5)
    ap.add_argument("--slab", type=float, default=3.0)
    ap.add_argument("--after", type=float, default=0.4,
                    help="how long past the faces to measure, in crossing times")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    harness.print_header("face_reflection: " + " ".join(f"--{k} {v}" for k, v in
                                                         vars(args).items()))
    c = lattice_sound_speed(scene_for(args.length, args.width, "wall", args.seed))
    until = (1.0 + args.after) * (0.5 * (args.length - args.slab)) / c
    free = measure(3 * args.length, args.width, "wall", args.amplitude, args.slab, until,
                   args.seed)
    print(f"at t = {until:.2f} s; the long tube keeps E/E0 {free['E']:.3f}, P/P0 "
          f"{free['P']:+.3f}")
    print("faces      E kept   P/P0    c measured / lattice  steps")
    for faces in args.faces.split(","):
        r = measure(args.length, args.width, faces.strip(), args.amplitude, args.slab, until,
                    args.seed)
        print(f"{faces:>8}  {r['E'] / free['E']:6.3f}  {r['P']:+6.3f}  {r['c_measured']:6.1f} / "
              f"{r['c_lattice']:.1f}  {r['steps']:6d}")


if __name__ == "__main__":
    main()
