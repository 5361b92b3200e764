"""Where a run's momentum along x comes from: the explosion, the forces on the gas, and the
particles the boundaries delete and add, per face, over time.

Runs SCENE (as `kazakami run` loads it) and tallies, every step, the x-momentum of the fluid:
what the explosion's sources give it (`emit`), what the forces give it (`force`: the pair
pass, whose pair terms cancel, leaves the open-face support and the walls), what the farfield
rule's face impedance gives it near x- and near x+ (`impedance x-`, `x+`), what leaves with
deleted particles and arrives with injected ones (per face), and the air's mean x-velocity
(`u_air`). Used to find why the farfield rule's air drifts more in a longer box
(docs/upwind.md): the explosion's momentum meets the x+ face, which sends it back.

    python studies/momentum_budget.py fig9a --resolution 0.4
    python studies/momentum_budget.py fig9d --resolution 0.4 --at 1,3,5,7,10

Backs docs/history/upwind.md, "Why a longer box drifts more", and docs/upwind.md, "How the
default measures" (what cannot be met together).
"""

from __future__ import annotations

import argparse

import numpy as np
from study_plan import harness

FACES = ("x-", "x+", "y-", "y+", "z-", "z+")


class Budget:
    """A `Simulation.clock` that tallies the x-momentum each stage changes."""

    def __init__(self, sim):
        from kazakami.particles import WALL

        self.sim = sim
        self.totals = dict(emit=0.0, force=0.0, imp_lo=0.0, imp_hi=0.0)
        self.out = np.zeros(6)
        self.into = np.zeros(6)
        p = sim.particles

        def momentum():
            n = p.n
            return float((p.mass[:n] * p.velocity[:n, 0] * (p.kind[:n] != WALL)).sum())

        def emit(run):
            before = momentum()
            run()
            self.totals["emit"] += momentum() - before

        def before_integrate(run):  # the farfield rule's face impedance
            n = p.n
            before = p.velocity[:n, 0].copy()
            run()
            dp = p.mass[:n] * (p.velocity[:n, 0] - before)
            low = p.position[:n, 0] < 0.5 * sim.box[0]
            self.totals["imp_lo"] += float(dp[low].sum())
            self.totals["imp_hi"] += float(dp[~low].sum())

        def boundaries(run):
            n0 = p.n
            ids, fluid0 = p.id[:n0].copy(), p.kind[:n0] != WALL
            px = p.mass[:n0] * p.velocity[:n0, 0]
            x = p.position[:n0]
            nearest = np.argmin(np.c_[x[:, 0], sim.box[0] - x[:, 0], x[:, 1], sim.box[1] - x[:, 1],
                                      x[:, 2], sim.box[2] - x[:, 2]], axis=1)
            run()
            gone = fluid0 & ~np.isin(ids, p.id[: p.n])
            new = ~np.isin(p.id[: p.n], ids)
            px_new = p.mass[: p.n] * p.velocity[: p.n, 0]
            for f in range(6):
                self.out[f] += px[gone & (nearest == f)].sum()
                self.into[f] += px_new[new & (p.inflow_face[: p.n] == f)].sum()

        tallies = {"emit": emit, "before_integrate": before_integrate, "boundaries": boundaries}

        def clock(name, run):
            tallies.get(name, lambda run: run())(run)

        def tallied_step():
            before = momentum()
            record = sim.step()
            self._force_step(momentum() - before)
            return record

        self._last = dict(self.totals)
        self._last_io = 0.0
        sim.clock = clock
        self.step = tallied_step

    def _force_step(self, change):
        """Book what is left of a step's change once the stages above are counted: the forces."""
        staged = sum(self.totals[k] - self._last[k] for k in ("emit", "imp_lo", "imp_hi"))
        io = float(self.into.sum() - self.out.sum())
        self.totals["force"] += change - staged - (io - self._last_io)
        self._last, self._last_io = dict(self.totals), io

    def u_air(self) -> float:
        from kazakami.particles import AIR

        p = self.sim.particles
        air = (p.kind[: p.n] == AIR) & ~p.pending[: p.n]
        return float(p.velocity[: p.n, 0][air].mean())


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--resolution", type=float, default=1.0)
    ap.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE")
    ap.add_argument("--at", default="0.5,1,2,3,5,7,10", help="report times, seconds")
    args = ap.parse_args(argv)
    from kazakami.scene import load_scene
    from kazakami.simulation import Simulation

    harness.print_header(f"momentum_budget {args.scene} --resolution {args.resolution} "
                         + " ".join(f"--set {s}" for s in args.set))
    times = [float(t) for t in args.at.split(",")]
    scene = load_scene(args.scene, [f"scene.duration={max(times)}", *args.set],
                       resolution=args.resolution)
    sim = Simulation(scene)
    budget = Budget(sim)
    print(f"{'t':>5} {'u_air':>7} {'emit':>8} {'force':>8} {'imp x-':>8} {'imp x+':>8} "
          f"{'in - out per face (' + ', '.join(FACES) + ')'}")
    for t in times:
        while sim.time < t - 1e-9:
            budget.step()
        b = budget.totals
        net = " ".join(f"{v:+7.0f}" for v in budget.into - budget.out)
        print(f"{sim.time:5.2f} {budget.u_air():+7.3f} {b['emit']:8.0f} {b['force']:8.0f} "
              f"{b['imp_lo']:8.0f} {b['imp_hi']:8.0f}  {net}", flush=True)


if __name__ == "__main__":
    main()
