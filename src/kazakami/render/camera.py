"""Pinhole camera: automatic framing of the domain box and projection.

A :class:`Camera` holds the eye position and an orthonormal basis
(``forward``, ``right``, ``up``) plus the tangents of the half fields of
view.  The ray through pixel centre (row, col) is
``forward + x*tan_h*right + y*tan_v*up`` with x, y in [-1, 1]
(x to the right of the image, y to the top).  The world is right-handed with
y up, so a physical camera on the z- side looking toward +z would show +x on
the *left*; the paper's figures show the Fig. 9 flame moving to the *right*
(toward x+), a left-handed view.  ``handedness = "left"`` (the default) mirrors
the image axis to match the paper; ``"right"`` gives the physical view.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # a hint only: the Blender add-on ships this module alone (blender/addon.py)
    from ..scene.render_settings import CameraSettings

# (azimuth, elevation) in degrees of the direction from the target toward the
# eye for the automatic views; azimuth 0 = the z- side, 90 = the x- side.
_VIEWS = {
    "front": (0.0, 10.0),
    "side": (90.0, 10.0),
    "top": (0.0, 89.0),
    "oblique": (-35.0, 22.0),
}


@dataclass(frozen=True)
class Camera:
    eye: np.ndarray  # (3,) float64
    forward: np.ndarray  # (3,) unit
    right: np.ndarray  # (3,) unit
    up: np.ndarray  # (3,) unit
    tan_h: float  # tan(horizontal half field of view)
    tan_v: float  # tan(vertical half field of view)
    width: int
    height: int

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World points (M,3) -> pixel coordinates (M,2) [col, row] and depth (M,).

        Pixel coordinates are continuous, with pixel centres at integer + 0.5.
        Points behind the eye get depth <= 0 (their coordinates are garbage).
        """
        v = np.asarray(points, dtype=np.float64) - self.eye
        depth = v @ self.forward
        safe = np.where(np.abs(depth) < 1e-12, 1e-12, depth)
        x = (v @ self.right) / (safe * self.tan_h)
        y = (v @ self.up) / (safe * self.tan_v)
        col = (x + 1.0) * 0.5 * self.width
        row = (1.0 - y) * 0.5 * self.height
        return np.stack([col, row], axis=1), depth


def _basis(forward: np.ndarray, up_hint: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    f = forward / np.linalg.norm(forward)
    r = np.cross(f, up_hint)
    if np.linalg.norm(r) < 1e-8:  # looking along the up hint: pick any perpendicular
        r = np.cross(f, np.array([0.0, 0.0, 1.0]))
        if np.linalg.norm(r) < 1e-8:
            r = np.cross(f, np.array([1.0, 0.0, 0.0]))
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    return f, r, u


def make_camera(settings: CameraSettings, domain_size, width: int, height: int) -> Camera:
    """Build the camera for a domain [0,Lx]x[0,Ly]x[0,Lz] (``domain_size`` (3,))."""
    L = np.asarray(domain_size, dtype=np.float64).reshape(3)
    tan_v = math.tan(math.radians(settings.fov) / 2.0)
    tan_h = tan_v * width / height
    target = (np.asarray(settings.target, dtype=np.float64) if settings.target is not None
              else 0.5 * L)
    up_hint = np.asarray(settings.up, dtype=np.float64)
    if np.linalg.norm(up_hint) == 0:
        up_hint = np.array([0.0, 1.0, 0.0])

    if settings.position is not None:
        eye = np.asarray(settings.position, dtype=np.float64)
        if np.linalg.norm(target - eye) < 1e-9:
            target = eye + np.array([0.0, 0.0, 1.0])
        f, r, u = _basis(target - eye, up_hint)
        return Camera(eye, f, _hand(r, settings), u, tan_h, tan_v, width, height)

    az, el = (math.radians(a) for a in _VIEWS[settings.view])
    # Direction from target toward the eye; azimuth 0 puts the eye at z-.
    to_eye = np.array([-math.sin(az) * math.cos(el), math.sin(el), -math.cos(az) * math.cos(el)])
    f, r, u = _basis(-to_eye, up_hint)
    corners = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], float) * L
    m = settings.margin
    centre = target.copy()
    for it in range(4):
        v = corners - centre
        x, y, z = v @ r, v @ u, v @ f
        # Corner at camera depth D + z must satisfy |x| <= tan_h (D + z) / m, same for y.
        dist = max(float(np.max(np.abs(x) * m / tan_h - z)),
                   float(np.max(np.abs(y) * m / tan_v - z)))
        dist = max(dist, 1e-3 + float(np.max(-z)))  # keep the whole box in front of the eye
        if settings.target is not None or it == 3:
            break
        # Perspective makes the picture lopsided (the near face looms); shift
        # the aim so the projected box sits in the middle of the frame.
        depth = dist + z
        px, py = x / (depth * tan_h), y / (depth * tan_v)
        cx = 0.5 * (px.min() + px.max())
        cy = 0.5 * (py.min() + py.max())
        centre = centre + dist * (cx * tan_h * r + cy * tan_v * u)
    eye = centre - f * dist
    return Camera(eye, f, _hand(r, settings), u, tan_h, tan_v, width, height)


def _hand(right: np.ndarray, settings: CameraSettings) -> np.ndarray:
    """The image's x axis: mirrored for a left-handed view (see the module docstring)."""
    return -right if settings.handedness == "left" else right
