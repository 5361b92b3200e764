"""Image-level behaviour of render_frame."""

from __future__ import annotations

import numpy as np

from kazakami.render import RenderSettings, render_frame
from kazakami.render.camera import make_camera
from kazakami.render.synthetic import ball, frame_of

DOMAIN = np.array([20.0, 10.0, 10.0])

CENTRE = (10.0, 5.0, 5.0)


def _lum(img):
    return img.astype(float) @ np.array([0.2126, 0.7152, 0.0722])


def _project(settings, point):
    """Camera and the continuous pixel coordinates (col, row) of a world point."""
    cam = make_camera(settings.camera, DOMAIN, settings.width, settings.height)
    px, _ = cam.project(np.array([point], float))
    return cam, float(px[0, 0]), float(px[0, 1])


def test_hot_ball_brighter_at_centre_than_rim():
    # Optically thin (small particles) and a low exposure, so neither the
    # medium nor the tone curve saturates: the long path through the middle
    # gathers more light than the short ones near the rim.
    # A black sky, so only the emission counts.
    st = RenderSettings(width=200, height=120, ground=False, outline=False, exposure=0.2,
                        background=(0, 0, 0))
    img = render_frame(frame_of(ball(CENTRE, 2.5, 3000, 1500.0, particle_radius=0.06)), st, DOMAIN)
    lum = _lum(img)
    cam, col, row = _project(st, CENTRE)
    rim_px, _ = cam.project(
        np.array([CENTRE]) + 2.2 * np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]])
    )
    r, c = int(row), int(col)
    centre = lum[r - 1 : r + 2, c - 1 : c + 2].mean()
    rim = np.mean([lum[int(y), int(x)] for x, y in rim_px])
    sky = _lum(np.array(st.background) * 255)
    assert centre > rim + 15, (centre, rim)
    assert rim > sky + 5, (rim, sky)  # the rim does glow, just less


def test_background_kept_exactly_where_rays_meet_nothing():
    st = RenderSettings(width=160, height=90, ground=False, outline=False)
    img = render_frame(frame_of(ball(CENTRE, 2.0, 3000, 1600.0)), st, DOMAIN)
    bg = np.round(np.array(st.background) * 255).astype(np.uint8)
    _cam, col, row = _project(st, CENTRE)
    rr, cc = np.mgrid[0 : st.height, 0 : st.width]
    # The ball (plus kernel spread) covers well under 30 pixels of radius here.
    far = np.hypot(rr + 0.5 - row, cc + 0.5 - col) > 30
    assert far.sum() > 0.5 * far.size
    assert np.array_equal(img[far], np.broadcast_to(bg, img[far].shape))
    assert not np.array_equal(img[int(row), int(col)], bg)


def test_background_exact_in_the_sky_with_default_look():
    st = RenderSettings(width=160, height=90)
    img = render_frame(frame_of(ball(CENTRE, 2.0, 3000, 1600.0)), st, DOMAIN)
    bg = np.round(np.array(st.background) * 255).astype(np.uint8)
    assert np.array_equal(img[0], np.broadcast_to(bg, img[0].shape))


def test_cold_smoke_in_front_darkens_the_fire():
    st = RenderSettings(width=200, height=120, ground=False)
    hot = ball(CENTRE, 2.5, 15000, 1700.0, seed=1)
    # Front view looks toward +z, so smaller z is nearer the camera.
    smoke = ball((CENTRE[0], CENTRE[1], CENTRE[2] - 3.5), 1.2, 6000, 300.0, seed=2)
    alone = render_frame(frame_of(hot), st, DOMAIN)
    behind = render_frame(frame_of(hot, smoke), st, DOMAIN)
    _cam, col, row = _project(st, CENTRE)
    r, c = int(row), int(col)
    assert _lum(behind[r, c]) < 0.5 * _lum(alone[r, c]), (behind[r, c], alone[r, c])
    # Smoke alone against the sky is darker than the sky: it absorbs.
    only_smoke = render_frame(frame_of(smoke), st, DOMAIN)
    _, c2, r2 = _project(st, (CENTRE[0], CENTRE[1], CENTRE[2] - 3.5))
    assert _lum(only_smoke[int(r2), int(c2)]) < 0.6 * _lum(np.array(st.background) * 255)


def test_cooling_changes_colour_from_yellow_white_to_red():
    st = RenderSettings(width=120, height=68, ground=False, outline=False)
    _cam, col, row = _project(st, CENTRE)
    px = {}
    for t in (1800.0, 1100.0):
        img = render_frame(frame_of(ball(CENTRE, 2.0, 15000, t)), st, DOMAIN)
        px[t] = img[int(row), int(col)].astype(int)
    r, g, b = px[1800.0]
    assert r > 230 and g > 200 and b > 120  # white-yellow
    r, g, b = px[1100.0]
    assert r > 2 * g and g > b  # red-orange


def test_requested_size_and_determinism():
    f = frame_of(ball(CENTRE, 2.0, 5000, 1500.0), ball((8, 2, 4), 1.0, 2000, 700.0))
    st = RenderSettings(width=123, height=77)
    a = render_frame(f, st, DOMAIN)
    b = render_frame(f, st, DOMAIN)
    assert a.shape == (77, 123, 3) and a.dtype == np.uint8
    assert np.array_equal(a, b)


def test_empty_frame_and_path_input(tmp_path):
    st = RenderSettings(width=64, height=36)
    f = frame_of(ball(CENTRE, 1.0, 10, 288.0, kind=0))  # air only: nothing to draw
    img = render_frame(f, st)  # domain from the frame
    assert img.shape == (36, 64, 3)
    path = tmp_path / "frame_000000.npz"
    np.savez(path, **frame_of(ball(CENTRE, 2.0, 2000, 1500.0)))
    assert np.array_equal(render_frame(path, st), render_frame(dict(np.load(path)), st, DOMAIN))


def test_hot_air_option_shows_hot_air_only_when_enabled():
    st = RenderSettings(width=120, height=68, ground=False, outline=False)
    air = ball(CENTRE, 2.0, 20000, 1500.0, kind=0)
    off = render_frame(frame_of(air), st, DOMAIN)
    on = render_frame(frame_of(air), st.model_copy(update={"hot_air": True}), DOMAIN)
    bg = np.round(np.array(st.background) * 255).astype(np.uint8)
    assert np.array_equal(off, np.broadcast_to(bg, off.shape))
    assert _lum(on).max() > _lum(bg) + 40


def test_camera_views_frame_the_domain():
    from kazakami.scene.render_settings import CameraSettings

    L = np.array([50.0, 20.0, 20.0])
    corners = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], float) * L
    for view in ("front", "side", "top", "oblique"):
        cam = make_camera(CameraSettings(view=view), L, 640, 360)
        px, depth = cam.project(corners)
        assert np.all(depth > 0), view
        assert np.all(
            (px[:, 0] >= 0) & (px[:, 0] <= 640) & (px[:, 1] >= 0) & (px[:, 1] <= 360)
        ), view
        # ... and fills it: the box spans most of the width or the height.
        span = max(np.ptp(px[:, 0]) / 640, np.ptp(px[:, 1]) / 360)
        assert span > 0.85, (view, span)
    front = make_camera(CameraSettings(), L, 640, 360)
    assert front.eye[2] < 0 and front.forward[2] > 0.9  # from z-, looking toward +z
