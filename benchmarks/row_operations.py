"""Row operations of the particle state, each against the earlier way, in one process:

- deletion: `Particles.remove` (one in-place pass over every field) against a parallel gather
  per field into a scratch buffer and back;
- cell sorting: `Particles.permute` (every field gathered in one pass into a spare set, which
  is swapped in) against the same gather and copy back per field, on a near-identity order
  (each row moves a few dozen places, as between two steps' binnings).

    python benchmarks/row_operations.py                    # 1,000,000 rows, 0.2% deleted
    python benchmarks/row_operations.py --rows 2500000 --share 0.01
"""

from __future__ import annotations

import argparse

import harness
import numpy as np
from numba import njit, prange

from kazakami.particles import FIELDS, Particles


@njit(parallel=True, cache=True)
def _gather(a, order, scratch):
    """`a[:n] = a[order]` through `scratch`: gather, then copy back."""
    for i in prange(len(order)):
        scratch[i] = a[order[i]]
    for i in prange(len(order)):
        a[i] = scratch[i]


def filled(n: int, seed: int = 0) -> Particles:
    rng = np.random.default_rng(seed)
    p = Particles(capacity=n + 16)
    p.add(rng.random((n, 3)), velocity=rng.random((n, 3)), temperature=rng.random(n) + 288.0)
    return p


_SCRATCH: dict = {}


def _scratch(a: np.ndarray) -> np.ndarray:
    """A reusable buffer shaped and typed like field `a` (one per dtype and shape), as before."""
    key = (a.dtype.str, a.shape[1:], len(a))
    if key not in _SCRATCH:
        _SCRATCH[key] = np.empty_like(a)
    return _SCRATCH[key]


def sorted_once(n: int) -> Particles:
    """A filled state that has been permuted once, as in a run: its spare set exists."""
    p = filled(n)
    p.permute(np.arange(n))
    return p


def remove_by_gather(p: Particles, doomed: np.ndarray) -> None:
    """The earlier `Particles.remove`: a parallel gather per field over the rows after the
    first deleted one."""
    first = int(np.argmax(doomed))
    keep = np.flatnonzero(~doomed[first:])
    for name in FIELDS:
        a = p._data[name]
        _gather(a[first: p.n], keep, _scratch(a)[: len(keep)])
    p.n = first + len(keep)


def permute_by_gather(p: Particles, order: np.ndarray) -> None:
    """The earlier `Particles.permute`: a parallel gather per field and a copy back."""
    for name in FIELDS:
        a = p._data[name]
        _gather(a[: p.n], order, _scratch(a)[: p.n])


def _timed(label_fns, make, arg, repeat) -> dict:
    timers = {label: harness.Timer() for label in label_fns}
    for r in range(repeat + 1):  # the first round compiles and is not counted
        for timer, fn in zip(timers.values(), label_fns.values()):
            p = make()
            if r == 0:
                fn(p, arg)
                continue
            with timer.measure():
                fn(p, arg)
    return timers


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rows", type=int, default=1_000_000)
    ap.add_argument("--share", type=float, default=0.002, help="share of rows deleted")
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    machine = harness.print_header("row operations: Particles.remove, Particles.permute")
    rng = np.random.default_rng(1)
    doomed = rng.random(args.rows) < args.share
    order = np.argsort(np.arange(args.rows) + rng.normal(0.0, 30.0, args.rows), kind="stable")
    removal = _timed({"gather per field (before)": remove_by_gather,
                      "one in-place pass (now)": Particles.remove},
                     lambda: filled(args.rows), doomed, args.repeat)
    sorting = _timed({"gather + copy back per field (before)": permute_by_gather,
                      "one gather into a spare set (now)": Particles.permute},
                     lambda: sorted_once(args.rows), order, args.repeat)
    print(f"{args.rows:,} rows, {int(doomed.sum()):,} deleted:")
    for label, timer in removal.items():
        print(f"  {label:38s} {timer.line(unit='ms')}")
    print(f"{args.rows:,} rows reordered (near-identity order):")
    for label, timer in sorting.items():
        print(f"  {label:38s} {timer.line(unit='ms')}")
    harness.print_footer(machine)


if __name__ == "__main__":
    main()
