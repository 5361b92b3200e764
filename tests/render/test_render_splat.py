"""Splatting: conservation and the voxel grid."""

from __future__ import annotations

import numpy as np
import pytest

from kazakami.render.colormap import ramp_lut
from kazakami.render.splat import MARGIN, make_grid, particle_weights, shade, smooth, splat
from kazakami.scene.render_settings import RenderSettings


def _particles(n, L, seed=0, outside=0):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0, 1, (n, 3)) * L
    if outside:  # some strays beyond the box: they must still be counted
        pos[:outside] = rng.uniform(-3, 3, (outside, 3)) * L
    return (
        pos.astype(np.float32),
        rng.uniform(0.1, 2.0, n).astype(np.float32),
        rng.uniform(0.1, 2.0, n).astype(np.float32),
        rng.uniform(288, 1800, n).astype(np.float32),
    )


@pytest.mark.parametrize("passes", [0, 1, 3])
def test_splatting_conserves_totals(passes):
    L = np.array([12.0, 6.0, 5.0])
    pos, wa, we, t = _particles(20000, L, outside=50)
    grid = make_grid(L, 0.4, MARGIN + passes)
    g = splat(pos, wa, we, t, grid)
    smooth(g, grid, pos, passes)
    sums = g.sum(axis=(0, 1, 2), dtype=np.float64)
    np.testing.assert_allclose(sums[0], wa.sum(dtype=np.float64), rtol=2e-5)
    np.testing.assert_allclose(sums[1], we.sum(dtype=np.float64), rtol=2e-5)
    np.testing.assert_allclose(sums[2], (we.astype(np.float64) * t).sum(), rtol=2e-5)
    assert sums[3] == 0


def test_single_particle_lands_where_it_is():
    L = np.array([4.0, 4.0, 4.0])
    grid = make_grid(L, 0.5)
    p = np.array([[1.3, 2.1, 0.7]], np.float32)
    g = splat(p, np.ones(1), np.ones(1), np.full(1, 1000.0), grid)
    w = g[..., 0]
    idx = np.indices(w.shape).reshape(3, -1).T
    centres = grid.origin + (idx + 0.5) * grid.voxel
    mean = (w.reshape(-1, 1) * centres).sum(axis=0) / w.sum()
    np.testing.assert_allclose(mean, p[0], atol=1e-5)  # the TSC kernel keeps the centroid
    assert np.count_nonzero(w) <= 27


def test_volume_fraction_weights_and_hot_air_selection():
    st = RenderSettings(hot_air=True, hot_air_weight=0.5, hot_air_absorption=0.0)
    frame = {
        "position": np.array([[1, 1, 1], [2, 2, 2], [3, 3, 3], [1, 2, 3]], np.float32),
        "temperature": np.array([1500, 300, 900, 1200], np.float32),
        "radius": np.array([0.3, 0.2, 0.25, 0.3], np.float32),
        "kind": np.array([1, 0, 0, 2], np.uint8),  # flame, cool air, hot air, wall
    }
    pos, wa, we, _t = particle_weights(frame, st, 0.5)
    assert len(pos) == 2  # the flame and the hot air
    v = 4 / 3 * np.pi * np.array([0.3, 0.25]) ** 3 / 0.5**3
    np.testing.assert_allclose(wa, [v[0], 0.0], rtol=1e-6)
    np.testing.assert_allclose(we, [v[0], 0.5 * v[1]], rtol=1e-6)


def test_shade_reports_occupied_box_and_emission():
    L = np.array([10.0, 10.0, 10.0])
    grid = make_grid(L, 0.5)
    p = np.array([[5.1, 4.9, 5.2]], np.float32)  # off the voxel faces
    g = splat(p, np.ones(1), np.ones(1), np.full(1, 1800.0), grid)
    lut, t0, t1 = ramp_lut(RenderSettings().ramp)
    sh = shade(g, lut, t0, t1, 1.0, grid)
    assert np.all(sh.hi - sh.lo == 2)  # TSC: 3 voxels per axis
    np.testing.assert_allclose(sh.centroid, p[0], atol=1e-4)
    np.testing.assert_allclose(sh.power, lut[-1] * grid.voxel**3, rtol=1e-4)
    assert shade(np.zeros_like(g), lut, t0, t1, 1.0, grid) is None


def test_grid_too_fine_is_refused():
    with pytest.raises(ValueError, match="voxel_size"):
        make_grid([500.0, 200.0, 200.0], 0.01)
