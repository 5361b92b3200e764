"""Greedy placement kernels against slow, obvious references."""

import numpy as np
import pytest

from kazakami.boundaries.exclusion import first_clear


def _first_clear_reference(groups, sep, obstacles):
    taken = [tuple(o) for o in obstacles]
    out = []
    for tries in groups:
        pick = tries[-1]
        for x in tries:
            if all(np.sum((np.array(o) - x) ** 2) >= sep * sep for o in taken):
                pick = x
                break
        out.append(pick)
        taken.append(tuple(pick))
    return np.array(out)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_first_clear_equals_the_reference(seed):
    rng = np.random.default_rng(seed)
    box = np.array([3.0, 2.0, 2.5])
    groups = rng.random((300, 6, 3)) * box  # crowded: many groups fall back to their last try
    obstacles = rng.random((200, 3)) * box
    got = first_clear(groups, 0.3, obstacles)
    want = _first_clear_reference(groups, 0.3, obstacles)
    np.testing.assert_array_equal(got, want)
    fell_back = np.all(got == groups[:, -1], axis=1)
    assert 0 < fell_back.sum() < len(groups)  # both branches are exercised


def test_first_clear_without_obstacles_and_empty():
    groups = np.array([[[0.0, 0, 0], [1, 0, 0]], [[0.1, 0, 0], [2, 0, 0]]])
    np.testing.assert_array_equal(first_clear(groups, 0.5, np.empty((0, 3))),
                                  [[0.0, 0, 0], [2, 0, 0]])
    assert first_clear(np.empty((0, 4, 3)), 0.5, np.empty((0, 3))).shape == (0, 3)
