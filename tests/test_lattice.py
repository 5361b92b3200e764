"""§4.2 placement: Table 1 of the paper, exactly."""

import json
from importlib import resources

import numpy as np
import pytest

from kazakami.lattice import air_radius, lattice_for
from kazakami.scene import validate_scene

TABLE1 = json.loads((resources.files("kazakami.scene") / "table1.json").read_text())["rows"]
DOMAINS = {tuple(r["size"]) + tuple(r["walls"]): r for r in TABLE1}


def _scene(size, walls):
    faces = {f: ("wall" if f in walls else "outflow") for f in ("x-", "x+", "y-", "y+", "z-", "z+")}
    return validate_scene({"domain": {"size": size}, "boundary": faces})


@pytest.mark.parametrize("row", list(DOMAINS.values()), ids=lambda r: r["figure"])
def test_table1_counts(row):
    lat = lattice_for(_scene(row["size"], row["walls"]))
    assert lat.counts() == (row["air"], row["wall"])
    air, wall = lat.positions()
    assert (len(air), len(wall)) == (row["air"], row["wall"])


def test_air_radius_and_spacing():
    assert air_radius(0.025, 288.0, 0.003) == pytest.approx(0.172765, abs=1e-6)
    lat = lattice_for(_scene([5.0, 5.0, 5.0], ["y-"]))
    assert lat.spacing == pytest.approx(0.276424, abs=1e-6)


def test_centres_on_every_face():
    lat = lattice_for(_scene([3.0, 2.0, 2.5], ["y-"]))
    air, wall = lat.positions()
    pts = np.vstack([air, wall])
    for axis, L in enumerate(lat.size):
        assert np.isclose(pts[:, axis].min(), 0.0) and np.isclose(pts[:, axis].max(), L)
    assert np.allclose(wall[:, 1], 0.0)
