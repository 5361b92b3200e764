"""Comparing runs: metrics over the region all runs share, and a Markdown report.

    >>> from kazakami.analysis import compare_runs, write_report
    >>> result = compare_runs(["runs/fig9a", "runs/fig9b"], after=0.5, voxel=1.0)
    >>> write_report(result, "compare")  # doctest: +SKIP

The ``kazakami compare`` command is :mod:`kazakami.analysis.commands`.
"""

from .compare import Comparison, RunMetrics, compare_runs
from .errors import AnalysisError
from .report import write_report

__all__ = ["AnalysisError", "Comparison", "RunMetrics", "compare_runs", "write_report"]
