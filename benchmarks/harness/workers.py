"""Measurements in a fresh subprocess (its own peak memory, its own numba cache or threads):
the benchmark script runs itself with `--_worker CASE --_out FILE` and the worker writes its
results to FILE as JSON."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Callable

from .memory import peak_rss_bytes

PEAK_KEY = "worker_peak_rss_bytes"
_worker_peaks: list[int] = []


def add_worker_flags(ap: argparse.ArgumentParser, cases: list[str]) -> None:
    """The hidden flags a script's workers are started with."""
    ap.add_argument("--_worker", choices=cases, help=argparse.SUPPRESS)
    ap.add_argument("--_out", help=argparse.SUPPRESS)


def serve_worker(args, work: Callable[[argparse.Namespace], dict]) -> int:
    """In the worker: run `work(args)` and write its result, with the worker's peak resident
    memory, to `--_out`."""
    result = {**work(args), PEAK_KEY: peak_rss_bytes()}
    with open(args._out, "w") as f:
        json.dump(result, f)
    return 0


def run_worker(script: str, argv: list[str], env: dict | None = None,
               timeout: float = 3600) -> dict:
    """Run `python script *argv --_out TMP` and return the JSON it wrote; a failure raises."""
    with tempfile.NamedTemporaryFile("r", suffix=".json", delete=False) as f:
        out = f.name
    try:
        cmd = [sys.executable, os.path.abspath(script), *argv, "--_out", out]
        proc = subprocess.run(cmd, env=env, timeout=timeout, check=False)
        if proc.returncode != 0:
            raise RuntimeError(f"worker {' '.join(argv)} failed with exit status "
                               f"{proc.returncode}")
        with open(out) as f:
            result = json.load(f)
    finally:
        os.unlink(out)
    _worker_peaks.append(result[PEAK_KEY])
    return result


def largest_worker_peak_rss_bytes() -> int | None:
    """The largest peak resident memory of the workers this process ran (None if none)."""
    return max(_worker_peaks, default=None)
