"""The benchmarks' shared harness: what was measured on which machine and code, how busy the
machine was, peak memory, repeated timings, subprocess workers, a run's step-log figures and
the printed report.

Every script in `benchmarks/` imports it as `import harness` (the script's folder is first on
`sys.path` when it runs as `python benchmarks/NAME.py`). It imports numba and kazakami only
inside its functions, so that a script can set NUMBA_* or OMP_* variables after importing it.
"""

from .load import IDLE_OTHER_CORES, wait_for_idle
from .machine import code_fingerprint, machine_line, threads_info
from .memory import MIB, peak_rss_bytes, reset_peak, rss_bytes
from .report import print_footer, print_header, write_json
from .runlog import log_figures
from .timing import Sample, Timer, median, stopwatch
from .workers import add_worker_flags, run_worker, serve_worker

__all__ = [
    "IDLE_OTHER_CORES",
    "MIB",
    "Sample",
    "Timer",
    "add_worker_flags",
    "code_fingerprint",
    "log_figures",
    "machine_line",
    "median",
    "peak_rss_bytes",
    "print_footer",
    "print_header",
    "reset_peak",
    "rss_bytes",
    "run_worker",
    "serve_worker",
    "stopwatch",
    "threads_info",
    "wait_for_idle",
    "write_json",
]
