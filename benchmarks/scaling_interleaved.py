"""The scaling series of `benchmarks/scaling.py` with every case in one process and their
steps alternating (100k, 300k, 1M, fig11, 100k, ...), so that a drift of the host's speed hits
every case alike: the fair test of "cost grows linearly" on a shared machine. Memory is not
measured per case here (the cases share the process); `scaling.py` gives it per case.

    python benchmarks/scaling_interleaved.py                 # 8 rounds
    python benchmarks/scaling_interleaved.py --rounds 12 --json out.json
"""

from __future__ import annotations

import argparse

import harness
from harness.cases import DEFAULT_CASES, SPREAD_TARGET, case_spec


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", default=DEFAULT_CASES)
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--json")
    args = ap.parse_args()
    import numba

    from kazakami import Simulation, load_scene

    machine = harness.print_header(f"scaling, interleaved: cases {args.cases}, "
                                   f"{args.rounds} rounds")
    numba.set_num_threads(args.threads)
    sims = {}
    for name in args.cases.split(","):
        spec = case_spec(name)
        sim = Simulation(load_scene(spec["scene"], overrides=['air.settle="none"',
                                                              *spec["overrides"]]))
        while sim.counts()["n_flame"] < spec["flames_first"]:
            sim.step()
        sim.step()  # one more, unmeasured
        sims[name] = sim
        print(f"{name}: {sim.particles.n:,} particles, {sim.counts()['n_flame']:,} flames",
              flush=True)
    timers = {name: harness.Timer() for name in sims}
    for _ in range(args.rounds):
        for name, sim in sims.items():
            with timers[name].measure(particles=sim.particles.n):
                sim.step()
    med = {name: t.stats()["particle_steps_per_s"]["median"] for name, t in timers.items()}
    for name, t in timers.items():
        print(f"  {name:6s} {t.line(noun='steps')}")
    spread = max(med.values()) / min(med.values())
    ok = "within" if spread <= SPREAD_TARGET else "NOT within"
    print(f"spread (max/min of the medians): {spread:.2f} ({ok} the 25 % target)")
    harness.print_footer(machine)
    harness.write_json(args.json, {
        "machine": machine, "medians": med, "spread": spread,
        "rates": {name: [s.particle_steps_per_s for s in t.samples]
                  for name, t in timers.items()}})


if __name__ == "__main__":
    main()
