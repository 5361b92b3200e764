"""Row-deletion benchmark: `Particles.remove` (one in-place pass over every field) against the
earlier way (a parallel gather per field into a scratch buffer and back), in one process.

    python benchmarks/remove_rows.py                    # 1,000,000 rows, 0.2% deleted
    python benchmarks/remove_rows.py --rows 2500000 --share 0.01
"""

from __future__ import annotations

import argparse

import harness
import numpy as np

from kazakami.particles import FIELDS, Particles, _gather


def filled(n: int, seed: int = 0) -> Particles:
    rng = np.random.default_rng(seed)
    p = Particles(capacity=n + 16)
    p.add(rng.random((n, 3)), velocity=rng.random((n, 3)), temperature=rng.random(n) + 288.0)
    return p


def remove_by_gather(p: Particles, doomed: np.ndarray) -> None:
    """The earlier `Particles.remove`: a parallel gather per field over the rows after the
    first deleted one."""
    first = int(np.argmax(doomed))
    keep = np.flatnonzero(~doomed[first:])
    for name in FIELDS:
        a = p._data[name]
        _gather(a[first: p.n], keep, p._scratch(a)[: len(keep)])
    p.n = first + len(keep)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rows", type=int, default=1_000_000)
    ap.add_argument("--share", type=float, default=0.002, help="share of rows deleted")
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    machine = harness.print_header("row deletion: Particles.remove")
    doomed = np.random.default_rng(1).random(args.rows) < args.share
    timers = {label: harness.Timer()
              for label in ("gather per field (before)", "one in-place pass (now)")}
    for r in range(args.repeat + 1):  # the first round compiles and is not counted
        for timer, fn in zip(timers.values(), (remove_by_gather, Particles.remove)):
            p = filled(args.rows)
            if r == 0:
                fn(p, doomed)
                continue
            with timer.measure():
                fn(p, doomed)
    print(f"{args.rows:,} rows, {int(doomed.sum()):,} deleted:")
    for label, timer in timers.items():
        print(f"  {label:28s} {timer.line(unit='ms')}")
    harness.print_footer(machine)


if __name__ == "__main__":
    main()
