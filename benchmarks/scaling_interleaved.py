"""The scaling series of `benchmarks/scaling.py` with every case in one process and their
steps alternating (100k, 300k, 1M, fig11, 100k, ...), so that a drift of the host's speed hits
every case alike: the fair test of "cost grows linearly" on a shared machine. Memory is not
measured here (the cases share the process); `scaling.py` gives it per case.

    python benchmarks/scaling_interleaved.py                 # 8 rounds
    python benchmarks/scaling_interleaved.py --rounds 12 --json out.json
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # the sibling benchmark scripts (benchmarks/ is no package)
import scaling


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", default=scaling.DEFAULT_CASES)
    ap.add_argument("--rounds", type=int, default=8)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--json")
    args = ap.parse_args()
    import numba

    from kazakami import Simulation, load_scene

    numba.set_num_threads(args.threads)
    sims = {}
    for name in args.cases.split(","):
        spec = scaling.case_spec(name)
        sim = Simulation(load_scene(spec["scene"], overrides=['air.settle="none"',
                                                              *spec["overrides"]]))
        while sim.counts()["n_flame"] < spec["flames_first"]:
            sim.step()
        sim.step()  # one more, unmeasured
        sims[name] = sim
        print(f"{name}: {sim.particles.n:,} particles, {sim.counts()['n_flame']:,} flames",
              flush=True)
    rates = {name: [] for name in sims}
    for _ in range(args.rounds):
        for name, sim in sims.items():
            n = sim.particles.n
            t0 = time.perf_counter()
            sim.step()
            rates[name].append(n / (time.perf_counter() - t0))
    med = {name: statistics.median(v) for name, v in rates.items()}
    for name, v in med.items():
        print(f"  {name:6s} median {v / 1e6:.2f} M particle-steps/s over {args.rounds} steps")
    spread = max(med.values()) / min(med.values())
    ok = "within" if spread <= scaling.SPREAD_TARGET else "NOT within"
    print(f"spread (max/min of the medians): {spread:.2f} ({ok} the 25 % target)")
    if args.json:
        Path(args.json).write_text(json.dumps({"medians": med, "rates": rates,
                                               "spread": spread}, indent=1))


if __name__ == "__main__":
    main()
