"""How busy the rest of the machine is: the benchmarks run on shared cores, where another
process taking a core slows a 2-thread numba kernel down several times."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

#: A measurement counts as uncontended while other processes use less than this many cores.
IDLE_OTHER_CORES = 0.25


def system_busy_s() -> float | None:
    """CPU seconds all processes of the machine have been busy (from /proc/stat), or None."""
    try:
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    # user nice system idle iowait irq softirq steal ...
    busy = v[0] + v[1] + v[2] + v[5] + v[6] + (v[7] if len(v) > 7 else 0)
    return busy / os.sysconf("SC_CLK_TCK")


def other_cores(busy_before: float | None, own_cpu_s: float, seconds: float) -> float | None:
    """Cores' worth of CPU used by every other process over the last `seconds` of wall time,
    since `system_busy_s()` gave `busy_before`, during which this process used `own_cpu_s`."""
    if busy_before is None or seconds <= 0:
        return None
    return max(0.0, (system_busy_s() - busy_before) - own_cpu_s) / seconds


@dataclass
class IdleWait:
    waited_s: float
    other_cores: float | None  # the last measured load of the others, in cores


def wait_for_idle(max_wait: float, window: float = 2.0) -> IdleWait:
    """Wait (up to `max_wait` s) until other processes use < IDLE_OTHER_CORES cores over a
    `window` of seconds."""
    t_start = time.monotonic()
    last_note = t_start
    while True:
        b0, c0 = system_busy_s(), time.process_time()
        if b0 is None:
            return IdleWait(time.monotonic() - t_start, None)
        time.sleep(window)
        others = other_cores(b0, time.process_time() - c0, window)
        now = time.monotonic()
        if others < IDLE_OTHER_CORES or now - t_start >= max_wait:
            if now - t_start > 1.5 * window:
                print(f"    waited {now - t_start:.0f} s for an idle machine (others now "
                      f"{others:.2f} cores)", flush=True)
            return IdleWait(now - t_start, others)
        if now - last_note > 30:
            print(f"    waiting: other processes use {others:.2f} cores", flush=True)
            last_note = now
