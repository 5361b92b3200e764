"""The particle state: adding, deleting (in order) and permuting rows."""

import numpy as np
import pytest

from kazakami.particles import FIELDS, Particles


def _filled(n, seed=0):
    rng = np.random.default_rng(seed)
    p = Particles(capacity=8)  # small: adding grows it
    p.add(rng.random((n, 3)), velocity=rng.random((n, 3)), temperature=rng.random(n) + 288,
          radius=rng.random(n), kind=rng.integers(0, 3, n).astype(np.uint8))
    return p


@pytest.mark.parametrize("pattern", ["none", "first", "last", "all", "random"])
def test_remove_keeps_the_order_of_the_others(pattern):
    p = _filled(1000)
    before = {name: getattr(p, name).copy() for name in FIELDS}
    doomed = {"none": np.zeros(1000, bool), "all": np.ones(1000, bool)}.get(pattern)
    if doomed is None:
        doomed = np.zeros(1000, bool)
        if pattern == "first":
            doomed[0] = True
        elif pattern == "last":
            doomed[-1] = True
        else:
            doomed = np.random.default_rng(1).random(1000) < 0.3
    assert p.remove(doomed) == doomed.sum()
    assert p.n == 1000 - doomed.sum()
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(p, name), before[name][~doomed], err_msg=name)


def test_permute_moves_every_field_through_growth_and_removal():
    """Every field must follow the order, and a later permute, growth, removal and addition
    must see the permuted state."""
    p = _filled(50)
    rng = np.random.default_rng(3)
    p.pending[::3] = True
    p.inflow_face[::3] = 2
    p.heat_rate[::5] = 7.0
    expected = {name: getattr(p, name).copy() for name in FIELDS}
    for _ in range(3):
        order = rng.permutation(p.n)
        p.permute(order)
        expected = {name: a[order] for name, a in expected.items()}
        for name in FIELDS:
            np.testing.assert_array_equal(getattr(p, name), expected[name], err_msg=name)
    p.add(np.ones((200, 3)))  # grows past the capacity
    order = rng.permutation(p.n)
    p.permute(order)
    assert np.array_equal(p.position[: 250][np.argsort(order)][:50], expected["position"])
    doomed = p.id % 4 == 0
    survivors = p.id[~doomed].copy()
    p.remove(doomed)
    np.testing.assert_array_equal(p.id, survivors)


def test_permute_and_ids_never_reused():
    p = _filled(50)
    order = np.random.default_rng(2).permutation(50)
    pos = p.position.copy()
    p.permute(order)
    np.testing.assert_array_equal(p.position, pos[order])
    p.remove(p.id % 2 == 0)
    rows = p.add(np.zeros((3, 3)))
    assert p.id[rows].min() == 50  # the counter goes on
