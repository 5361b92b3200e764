"""The default front view shows world +x to the right, as the paper's Fig. 9 does."""

import numpy as np

from kazakami.render import render_frame
from kazakami.scene.render_settings import CameraSettings, RenderSettings

BOX = [20.0, 8.0, 10.0]


def _frame(x):
    n = 2000
    pos = (np.random.default_rng(0).normal(size=(n, 3)) * 0.6 + [x, 3.0, 5.0]).astype(np.float32)
    return dict(position=pos, temperature=np.full(n, 1500, np.float32),
                radius=np.full(n, 0.3, np.float32), kind=np.ones(n, np.uint8),
                pending=np.zeros(n, bool), velocity=np.zeros((n, 3), np.float32),
                id=np.arange(n), time=np.float64(0), step=np.int64(0),
                domain_size=np.array(BOX))


def _flame_column(x, settings):
    diff = (render_frame(_frame(x), settings, BOX).astype(float)
            - render_frame(_frame(-50.0), settings, BOX).astype(float)).sum(axis=2).clip(min=0)
    return (diff * np.arange(diff.shape[1])).sum() / diff.sum()


def test_front_view_has_plus_x_on_the_right_and_right_handed_mirrors_it():
    s = RenderSettings()
    assert _flame_column(16.0, s) > 0.6 * s.width > 0.4 * s.width > _flame_column(4.0, s)
    mirrored = RenderSettings(camera=CameraSettings(handedness="right"))
    assert _flame_column(16.0, mirrored) < 0.4 * s.width
