"""Repeated measurements: wall and CPU seconds of each, the cores other processes used
meanwhile, and their median / min / max, also as particle-steps per second."""

from __future__ import annotations

import statistics
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

from .load import IDLE_OTHER_CORES, other_cores, system_busy_s


def median(xs):
    """The median of the values that are not None, or None if there are none."""
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def summary(xs) -> dict:
    """count, median, min and max of the values that are not None (None where empty)."""
    xs = [x for x in xs if x is not None]
    return {"count": len(xs), "median": median(xs), "min": min(xs, default=None),
            "max": max(xs, default=None)}


@dataclass
class Sample:
    """One measurement; `particles` (the live particle count of a step) makes it a step."""

    wall_s: float = 0.0
    cpu_s: float = 0.0  # of this process, all threads
    other_cores: float | None = None  # cores used by other processes meanwhile
    particles: int | None = None

    @property
    def particle_steps_per_s(self) -> float | None:
        return None if self.particles is None else self.particles / self.wall_s

    @property
    def uncontended(self) -> bool:
        return self.other_cores is not None and self.other_cores < IDLE_OTHER_CORES


@contextmanager
def stopwatch(particles: int | None = None) -> Iterator[Sample]:
    """Time the block into the Sample it yields (set `.particles` inside if known only then)."""
    s = Sample(particles=particles)
    b0, c0, t0 = system_busy_s(), time.process_time(), time.perf_counter()
    try:
        yield s
    finally:
        s.wall_s = time.perf_counter() - t0
        s.cpu_s = time.process_time() - c0
        s.other_cores = other_cores(b0, s.cpu_s, s.wall_s)


class Timer:
    """The samples of one repeated measurement: `with timer.measure(): ...` per repeat."""

    def __init__(self, samples: list[Sample] | None = None):
        self.samples: list[Sample] = samples if samples is not None else []

    @contextmanager
    def measure(self, particles: int | None = None) -> Iterator[Sample]:
        with stopwatch(particles) as s:
            yield s
        self.samples.append(s)

    def stats(self) -> dict:
        """Seconds and particle-steps/s (median, min, max) over all samples, the median load
        of the others, and the particle-steps/s of the uncontended samples alone."""
        idle = [s for s in self.samples if s.uncontended]
        rates = [s.particle_steps_per_s for s in self.samples]
        return {
            "seconds": summary([s.wall_s for s in self.samples]),
            "particle_steps_per_s": summary(rates) if any(r is not None for r in rates) else None,
            "other_cores_median": median([s.other_cores for s in self.samples]),
            "uncontended": len(idle),
            "uncontended_particle_steps_per_s": median([s.particle_steps_per_s for s in idle]),
        }

    def line(self, unit: str = "s", noun: str = "runs") -> str:
        """'median 0.123 s (min 0.120, max 0.131; 5 runs)' and, for steps, ', 4.21 M
        particle-steps/s (min-max 4.00-4.30)'; `unit` "ms" prints milliseconds."""
        st = self.stats()
        s = st["seconds"]
        k = 1e3 if unit == "ms" else 1.0
        text = (f"median {s['median'] * k:.3f} {unit} (min {s['min'] * k:.3f}, max "
                f"{s['max'] * k:.3f}; {s['count']} {noun})")
        r = st["particle_steps_per_s"]
        if r:
            text += (f", {r['median'] / 1e6:.2f} M particle-steps/s (min-max "
                     f"{r['min'] / 1e6:.2f}-{r['max'] / 1e6:.2f})")
        return text
