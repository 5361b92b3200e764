import shutil

import pytest
from robustness_helpers import tiny_scene

from kazakami.cli import main


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    """A finished run of the tiny scene (six frames, checkpoints at frames 4 and 6)."""
    folder = tmp_path_factory.mktemp("finished")
    out = folder / "run"
    assert main(["run", str(tiny_scene(folder)), "-o", str(out), "-q"]) == 0
    return out


@pytest.fixture
def run_copy(finished_run, tmp_path):
    """A copy of `finished_run` to damage."""
    return shutil.copytree(finished_run, tmp_path / "copy")
