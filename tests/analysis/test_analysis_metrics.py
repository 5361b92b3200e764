"""The metric functions on constructed arrays (no simulation)."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest

from kazakami.analysis import metrics as m

X = np.array([1.0, 0.0, 0.0])
Y = np.array([0.0, 1.0, 0.0])


def cloud(n=4000, centre=(4.0, 2.0, 2.0), sigma=0.7, seed=0):
    """Flame-like cloud: Gaussian positions, temperatures 500-1800."""
    rng = np.random.default_rng(seed)
    position = rng.normal(centre, sigma, size=(n, 3))
    temperature = rng.uniform(500, 1800, size=n)
    return position, temperature


def test_parse_direction_names_and_vectors():
    assert np.array_equal(m.parse_direction("x-"), [-1.0, 0.0, 0.0])
    assert np.array_equal(m.parse_direction("Z+"), [0.0, 0.0, 1.0])
    assert np.allclose(m.parse_direction([0, 3, 4]), [0, 0.6, 0.8])
    for bad in ("up", "x", [0, 0, 0], [1, 2]):
        with pytest.raises(ValueError):
            m.parse_direction(bad)


def test_explosion_direction_weights_by_count_and_defaults_to_up():
    d = m.explosion_direction([1, 3], [(2, 0, 0), (0, 1, 0)])
    assert np.allclose(d, np.array([2.0, 3.0, 0.0]) / np.sqrt(13))
    # opposite blasts cancel: the flames rise, so +y
    assert np.array_equal(m.explosion_direction([5, 5], [(1, 0, 0), (-1, 0, 0)]), Y)
    assert np.array_equal(m.explosion_direction([], []), Y)


def test_backflow_is_one_backward_zero_forward():
    rng = np.random.default_rng(1)
    speed = rng.uniform(0.1, 3.0, size=(500, 1))
    jitter = rng.normal(0, 0.05, size=(500, 3)) * [0, 1, 1]  # sideways: no effect
    backward = -speed * X + jitter
    assert m.backflow_index(backward, X) == 1.0
    assert m.backflow_index(-backward, X) == 0.0
    mixed = np.vstack([backward[:3], -backward[:1]])
    assert m.backflow_index(mixed, X) == 0.75
    assert np.isnan(m.backflow_index(np.zeros((0, 3)), X))


def test_flame_front_equals_numpy():
    position, _ = cloud(seed=2)
    d = np.array([1.0, 1.0, 0.0]) / np.sqrt(2)
    mean, p90 = m.flame_front(position, d)
    along = position @ d
    assert mean == pytest.approx(along.mean(), rel=1e-12)
    assert p90 == pytest.approx(np.percentile(along, 90), rel=1e-12)
    assert p90 > mean
    assert all(np.isnan(m.flame_front(np.zeros((0, 3)), d)))


def test_mean_velocity_and_empty():
    v = np.array([[1.0, 2.0, 3.0], [3.0, 0.0, -1.0]])
    assert np.array_equal(m.mean_velocity(v), [2.0, 1.0, 1.0])
    assert np.isnan(m.mean_velocity(np.zeros((0, 3)))).all()


def test_common_region_and_inside_clip_to_the_intersection():
    upper = m.common_region([(8.0, 4.0, 4.0), (4.0, 6.0, 4.0), (10.0, 4.0, 3.0)])
    assert np.array_equal(upper, [4.0, 4.0, 3.0])
    p = np.array([[0, 0, 0], [4, 4, 3], [4.01, 1, 1], [1, 1, 3.5], [-0.1, 1, 1], [2, 2, 2]])
    assert m.inside(p, upper).tolist() == [True, True, False, False, False, True]


def test_common_box_is_the_intersection_of_the_moved_boxes():
    sizes = [(4.0, 4.0, 4.0), (8.0, 6.0, 4.0), (5.0, 5.0, 5.0)]
    # [0, 4]^3, [-2, 6] x [1, 7] x [1, 5], [0.5, 5.5] x [-1, 4] x [0, 5]
    lower, upper = m.common_box(sizes, [(0, 0, 0), (-2, 1, 1), (0.5, -1, 0)])
    assert np.array_equal(lower, [0.5, 1.0, 1.0])
    assert np.array_equal(upper, [4.0, 4.0, 4.0])
    lower, upper = m.common_box(sizes, np.zeros((3, 3)))
    assert np.array_equal(lower, [0.0, 0.0, 0.0])
    assert np.array_equal(upper, m.common_region(sizes))


def test_region_and_voxel_grid_start_at_the_lower_corner():
    lower, upper = np.array([1.0, 2.0, 0.0]), np.array([4.0, 4.0, 4.0])
    p = np.array([[1, 2, 0], [0.9, 3, 1], [2, 1.9, 1], [4, 4, 4], [3, 3, 3]], float)
    assert m.inside(p, upper, lower).tolist() == [True, False, False, True, True]
    kind, pending = np.ones(5, np.uint8), np.zeros(5, bool)
    flames, _ = m.groups(kind, pending, p, upper, lower)
    assert flames.tolist() == [True, False, False, True, True]
    # the grid moves with the region: moved points in the moved region fill the same voxels
    position = np.array([[0.2, 0.5, 0.5], [0.9, 0.1, 0.1], [2.4, 0.5, 0.5], [2.5, 1.0, 1.0]])
    temperature = np.array([300.0, 388.0, 1288.0, 298.0])
    field = m.temperature_field(position, temperature, 288.0, [2.5, 1.0, 1.0], 1.0)
    moved = m.temperature_field(position + lower, temperature, 288.0, lower + [2.5, 1.0, 1.0],
                                1.0, lower)
    assert moved.tolist() == field.tolist() == [12.0 + 100.0, 0.0, 1000.0 + 10.0]


def test_groups_ignore_particles_outside_the_region_pending_and_walls():
    position = np.array([[1, 1, 1], [5, 1, 1], [1, 1, 1], [1, 1, 1], [1, 1, 1], [5, 1, 1]], float)
    kind = np.array([1, 1, 0, 0, 2, 0], np.uint8)
    pending = np.array([False, False, False, True, False, False])
    flames, air = m.groups(kind, pending, position, [4.0, 4.0, 4.0])
    assert flames.tolist() == [True, False, False, False, False, False]
    assert air.tolist() == [False, False, True, False, False, False]


def test_temperature_field_sums_excess_per_voxel_with_partial_last_voxel():
    upper = [2.5, 1.0, 1.0]  # 3 voxels along x, the last one half
    assert m.voxel_shape(upper, 1.0) == (3, 1, 1)
    assert m.voxel_shape([2.0, 1.0, 1.0], 1.0) == (2, 1, 1)  # no empty extra voxel
    position = np.array([[0.2, 0.5, 0.5], [0.9, 0.1, 0.1], [2.4, 0.5, 0.5], [2.5, 1.0, 1.0]])
    temperature = np.array([300.0, 388.0, 1288.0, 298.0])
    field = m.temperature_field(position, temperature, 288.0, upper, 1.0)
    assert field.tolist() == [12.0 + 100.0, 0.0, 1000.0 + 10.0]


def test_discrepancy_zero_for_itself_one_for_disjoint_and_empty():
    upper = [16.0, 4.0, 4.0]
    position, temperature = cloud()
    field = m.temperature_field(position, temperature, 288.0, upper, 1.0)
    assert m.discrepancy(field, field) == 0.0
    far = m.temperature_field(position + [8.0, 0, 0], temperature, 288.0, upper, 1.0)
    assert m.discrepancy(field, far) == pytest.approx(1.0)
    empty = np.zeros_like(field)
    assert m.discrepancy(empty, empty) == 0.0
    assert m.discrepancy(field, empty) == 1.0


def test_discrepancy_grows_with_the_shift():
    upper = [16.0, 4.0, 4.0]
    position, temperature = cloud()
    reference = m.temperature_field(position, temperature, 288.0, upper, 1.0)
    values = [m.discrepancy(m.temperature_field(position + [s, 0, 0], temperature, 288.0,
                                                upper, 1.0), reference)
              for s in (0.5, 1.0, 2.0, 4.0)]
    assert all(a < b for a, b in pairwise(values)), values
    assert 0.1 < values[0] < values[-1] <= 1.0


def test_time_average_uses_the_window_and_skips_nan():
    times = np.array([0.0, 0.25, 0.49999999999, 0.75, 1.0])
    values = np.array([100.0, 100.0, 1.0, np.nan, 3.0])
    assert m.time_average(times, values, 0.5) == 2.0  # 0.4999... counts as 0.5
    assert np.isnan(m.time_average(times, values, 2.0))
