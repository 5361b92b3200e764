"""Row-deletion benchmark: `Particles.remove` (one in-place pass over every field) against the
earlier way (a parallel gather per field into a scratch buffer and back), in one process.

    python benchmarks/remove_rows.py                    # 1,000,000 rows, 0.2% deleted
    python benchmarks/remove_rows.py --rows 2500000 --share 0.01
"""

from __future__ import annotations

import argparse
import statistics
import time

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
    doomed = np.random.default_rng(1).random(args.rows) < args.share
    times = {"gather per field (before)": [], "one in-place pass (now)": []}
    for _ in range(args.repeat + 1):  # the first round compiles
        for label, fn in zip(times, (remove_by_gather, Particles.remove)):
            p = filled(args.rows)
            t0 = time.perf_counter()
            fn(p, doomed)
            times[label].append(time.perf_counter() - t0)
    print(f"{args.rows:,} rows, {int(doomed.sum()):,} deleted, median of {args.repeat}:")
    for label, ts in times.items():
        print(f"  {label:28s} {statistics.median(ts[1:]) * 1e3:7.1f} ms")


if __name__ == "__main__":
    main()
