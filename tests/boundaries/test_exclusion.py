"""Greedy placement kernels against slow, obvious references."""

import numpy as np
import pytest

from kazakami.boundaries.exclusion import clearest_try


def _clearest_try_reference(groups, sep, obstacles):
    taken = [np.array(o) for o in obstacles]
    out = []
    for tries in groups:
        room = [min([np.linalg.norm(o - x) for o in taken] + [sep]) for x in tries]
        clear = [k for k, d in enumerate(room) if d >= sep]
        pick = tries[clear[0] if clear else int(np.argmax(room))]
        out.append(pick)
        taken.append(pick)
    return np.array(out)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_clearest_try_equals_the_reference(seed):
    rng = np.random.default_rng(seed)
    box = np.array([3.0, 2.0, 2.5])
    groups = rng.random((300, 6, 3)) * box  # crowded: many groups have no clear try
    obstacles = rng.random((200, 3)) * box
    got = clearest_try(groups, 0.3, obstacles)
    want = _clearest_try_reference(groups, 0.3, obstacles)
    np.testing.assert_allclose(got, want, rtol=0, atol=0)
    taken = np.concatenate([obstacles, got])
    room = np.array([np.sort(np.linalg.norm(taken - x, axis=1))[1] for x in got])
    crowded = room < 0.3
    assert 0 < crowded.sum() < len(groups)  # both branches are exercised
    # some crowded group took a try in the middle: the roomiest, not the first or the last
    middle = (np.any(got[crowded] != groups[crowded, 0], axis=1)
              & np.any(got[crowded] != groups[crowded, -1], axis=1))
    assert middle.any()


def test_clearest_try_without_obstacles_and_empty():
    groups = np.array([[[0.0, 0, 0], [1, 0, 0]], [[0.1, 0, 0], [2, 0, 0]]])
    np.testing.assert_array_equal(clearest_try(groups, 0.5, np.empty((0, 3))),
                                  [[0.0, 0, 0], [2, 0, 0]])
    assert clearest_try(np.empty((0, 4, 3)), 0.5, np.empty((0, 3))).shape == (0, 3)
