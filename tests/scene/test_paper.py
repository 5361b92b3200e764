"""The paper's runs (Table 1) as built-in scenes, with the paper's rules taken literally."""

import numpy as np
import pytest

from kazakami.cli import main
from kazakami.lattice import lattice_for
from kazakami.scene import load_scene
from kazakami.scene.paper import TABLE1_RUNS, table1

ROWS = table1()


def test_every_row_of_table1_has_a_scene():
    assert len(ROWS) == len(TABLE1_RUNS) == 17
    assert len({r["scene"] for r in ROWS}) == 17


@pytest.mark.parametrize("row", ROWS, ids=lambda r: r["scene"])
def test_counts_and_rules_equal_table1(row):
    s = load_scene(row["scene"])
    assert lattice_for(s).counts() == (row["air"], row["wall"])
    assert sum(e.count for e in s.explosion) == row["flame"]
    assert s.boundary.setting == row["setting"]
    assert (sorted(f for f, r in s.boundary.faces.items() if r.type == "wall")
            == sorted(row["walls"]))
    periodic = {f for f, r in s.boundary.faces.items() if r.type == "periodic"}
    assert periodic == ({"x-", "x+", "z-", "z+"} if row["setting"] == "periodic" else set())
    # the paper's rules, literally: its lattice, its variant of the upwind rule
    assert s.air.settle == "none" and s.boundary.upwind.variant == "paper"
    assert s.scene.duration == (15.0 if row["figure"] == "11" else 10.0)


@pytest.mark.parametrize("size", "abcd")
def test_fig9_is_a_lateral_explosion_without_buoyancy(size):
    for name in (f"fig9{size}", f"fig9{size}-inflow"):
        s = load_scene(name)
        assert s.model.c_buo == 0.0
        (e,) = s.explosion
        assert e.velocity[0] > 0 and e.velocity[1:] == (0.0, 0.0)
        assert e.position == load_scene("fig9a").explosion[0].position  # same place, longer box


def test_bare_names_are_kazakamis_defaults():
    s = load_scene("fig9a")
    assert s.air.settle == "fire" and s.boundary.upwind.variant == "farfield"
    assert s.boundary.setting == "upwind"


def test_fig10_and_fig11_explosions():
    f10 = load_scene("fig10-upwind")
    assert len(f10.explosion) == 3
    f11 = load_scene("fig11-upwind")
    assert len(f11.explosion) == 9
    directions = np.array([e.velocity for e in f11.explosion])
    # first two left and right, then front and back, then five more in other directions
    assert directions[0, 0] < 0 < directions[1, 0]
    assert directions[2, 2] < 0 < directions[3, 2]
    assert len({tuple(np.sign(d)) for d in directions[4:]}) == 5
    assert len({e.start for e in f11.explosion[4:]}) == 5
    assert max(e.start + e.duration for e in f11.explosion) < f11.scene.duration


def test_scenes_lists_the_table1_runs(capsys):
    assert main(["scenes"]) == 0
    out = capsys.readouterr().out
    for _, name in TABLE1_RUNS:
        assert name in out
