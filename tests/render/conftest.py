"""Fixtures for the renderer tests (helpers live in kazakami.render.synthetic)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from kazakami.render.synthetic import ball, frame_of


def write_tiny_run(
    path: Path, frames: int = 4, name: str = "tiny", fps: float = 10, render_toml: str = ""
) -> Path:
    """A run folder with a small hot ball that rises and cools, among cold air."""
    (path / "frames").mkdir(parents=True)
    (path / "scene.toml").write_text(f'[scene]\nname = "{name}"\nfps = {fps}\n\n{render_toml}')
    for i in range(frames):
        f = frame_of(
            ball((10, 3 + i, 5), 1.5, 800, 1700 - 250 * i, seed=i),
            ball((10, 5, 5), 9.0, 300, 288.0, kind=0, seed=99),  # ambient air: not drawn
            time=i / fps,
            step=10 * i,
        )
        np.savez(path / "frames" / f"frame_{i:06d}.npz", **f)
    return path


@pytest.fixture
def tiny_run(tmp_path):
    """Factory: ``tiny_run(name, frames=4, render_toml="")`` -> run folder under tmp_path."""

    def make(name="tiny", **kw):
        return write_tiny_run(tmp_path / name, name=name, **kw)

    return make
