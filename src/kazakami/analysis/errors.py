"""The one exception of the comparison tool."""

from __future__ import annotations


class AnalysisError(ValueError):
    """Bad input for a comparison (missing or unfinished run, different fps, unknown reference,
    unusable report folder). The message names the folder or flag; the CLI prints it and
    exits with status 2."""
