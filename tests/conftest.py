import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))  # tests/reference.py


@pytest.fixture(autouse=True)
def _settle_cache(tmp_path_factory, monkeypatch):
    """Keep settled atmospheres of the tests out of the user's cache."""
    monkeypatch.setenv("KAZAKAMI_CACHE", str(tmp_path_factory.getbasetemp() / "settle-cache"))
