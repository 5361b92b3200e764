"""Tiny real runs for the comparison tests, built once per session (each < 1 s)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from analysis_helpers import make_run


@pytest.fixture(scope="session")
def runs(tmp_path_factory) -> dict[str, Path]:
    """Two finished runs: ``small`` (4 x 4 x 4) and ``wide`` (8 x 4 x 4, the larger)."""
    base = tmp_path_factory.mktemp("analysis-runs")
    return {"small": make_run(base / "small", size=(4, 4, 4)),
            "wide": make_run(base / "wide", size=(8, 4, 4))}


@pytest.fixture
def run_copy(runs, tmp_path):
    """Factory: ``run_copy(name, dest_name)`` -> a private copy of a session run to modify."""
    def copy(name: str, dest: str | None = None) -> Path:
        return Path(shutil.copytree(runs[name], tmp_path / (dest or f"{name}-copy")))
    return copy
