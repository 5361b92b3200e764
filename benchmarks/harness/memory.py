"""Resident memory of this process (Linux): now, its peak, and a reset of the peak, so that a
benchmark can measure the peak of one phase above a baseline."""

from __future__ import annotations

import resource

MIB = 2**20


def _status_kb(field: str) -> int | None:
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(field + ":"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def peak_rss_bytes() -> int:
    """The peak resident set size of this process (since the last `reset_peak`)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: KiB


def children_peak_rss_bytes() -> int:
    """The peak resident set size of the largest finished child process (0 if none). A child
    forked from a large process counts that process's pages until it execs: use it where the
    children are the measured runs and this process is small."""
    return resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024


def rss_bytes() -> int:
    """The resident set size now."""
    kb = _status_kb("VmRSS")
    return kb * 1024 if kb is not None else peak_rss_bytes()


def reset_peak() -> bool:
    """Reset the peak RSS (VmHWM and ru_maxrss) to the current RSS (Linux >= 4.0); False where
    the kernel does not allow it (the peak then includes everything before)."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False
