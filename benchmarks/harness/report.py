"""The printed report's frame: a header (title, machine, load) before a benchmark measures,
a footer (load, peak memory, numba threads) after, and the JSON copy of its figures."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from .machine import machine_info, machine_line, threads_info
from .memory import MIB, children_peak_rss_bytes, peak_rss_bytes
from .workers import largest_worker_peak_rss_bytes


def print_header(title: str) -> dict:
    """Print the title and the machine; return `machine_info()` for the JSON report."""
    m = machine_info()
    print(title)
    print(machine_line(m))
    print("load average at start " + ", ".join(f"{v:.2f}" for v in m["loadavg_start"]),
          flush=True)
    return m


def print_footer(machine: dict, children: bool = False) -> None:
    """Record the load average and the peak memory at the end into `machine` and print them
    (of this process, its workers, and with `children` its largest child process), with
    numba's threads where a parallel kernel ran in this process."""
    machine["loadavg_end"] = list(os.getloadavg())
    machine["peak_rss_mib"] = peak_rss_bytes() / MIB
    workers = largest_worker_peak_rss_bytes()
    machine["largest_worker_peak_rss_mib"] = workers / MIB if workers else None
    print()
    print("load average at end " + ", ".join(f"{v:.2f}" for v in machine["loadavg_end"]))
    text = f"peak memory: {machine['peak_rss_mib']:.0f} MiB resident (this process)"
    if workers:
        text += f", {workers / MIB:.0f} MiB (largest worker subprocess)"
    if children:
        machine["largest_child_peak_rss_mib"] = children_peak_rss_bytes() / MIB
        text += f", {machine['largest_child_peak_rss_mib']:.0f} MiB (largest child process)"
    print(text)
    if "numba" in sys.modules:
        t = threads_info()
        if t["threading_layer"] != "not initialised":
            machine["threads"] = t
            print(f"numba threads: {t['numba_threads_used']} (NUMBA_NUM_THREADS "
                  f"{t['numba_num_threads_config']}), layer {t['threading_layer']}")


def write_json(path: str | None, report: dict) -> None:
    """Write `report` as JSON to `path` ('-': stdout; None: nothing)."""
    if not path:
        return
    text = json.dumps(report, indent=1)
    if path == "-":
        print(text)
    else:
        Path(path).write_text(text)
        print(f"wrote {path}")
