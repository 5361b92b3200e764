"""What lies behind the fire: sky, ground plane and the domain outline.

Everything here is in display colour (0..1) and vectorised with numpy; the
ray marcher only computes the medium in front of it.
"""

from __future__ import annotations

import numpy as np

from .camera import Camera
from .colormap import tone_map


def pixel_rays(camera: Camera) -> np.ndarray:
    """Unit ray directions through the pixel centres, (H, W, 3) float64."""
    H, W = camera.height, camera.width
    x = (2.0 * (np.arange(W) + 0.5) / W - 1.0) * camera.tan_h
    y = (1.0 - 2.0 * (np.arange(H) + 0.5) / H) * camera.tan_v
    d = (
        camera.forward[None, None, :]
        + x[None, :, None] * camera.right[None, None, :]
        + y[:, None, None] * camera.up[None, None, :]
    )
    return d / np.linalg.norm(d, axis=2, keepdims=True)


class Backdrop:
    """Sky, ground and outline for one camera, computed once and reused for
    every frame; only the fire's glow on the ground changes per frame.

    Arrays: ``base`` (H, W, 3) display colour with the outline blended in;
    ``hit`` (H, W) bool ground pixels; ``points`` (G, 3) ground points of
    those pixels; ``keep`` (G, 1) factor (fog x outline transparency) that
    scales light added to them.
    """

    def __init__(self, camera: Camera, settings, domain_size):
        H, W = camera.height, camera.width
        bg = np.asarray(settings.background, dtype=np.float64)
        base = np.broadcast_to(bg, (H, W, 3)).copy()
        self.hit = np.zeros((H, W), bool)
        self.points = np.zeros((0, 3))
        fog = np.zeros((0, 1))
        eye = camera.eye
        L = np.asarray(domain_size, dtype=np.float64)
        if settings.ground and eye[1] > 0.0:
            d = pixel_rays(camera)
            self.hit = d[..., 1] < -1e-9
            dh = d[self.hit]
            t = -eye[1] / dh[:, 1]
            p = eye[None, :] + t[:, None] * dh
            col = np.broadcast_to(np.asarray(settings.ground_color, np.float64), p.shape).copy()
            if settings.ground_grid > 0:
                # Anti-aliased grid lines: width grows with the pixel footprint
                # on the ground, and the lines fade out once they get denser
                # than a few pixels.
                sp = settings.ground_grid
                pix = 2.0 * camera.tan_v / H
                foot = t * pix / np.maximum(-dh[:, 1], 0.05)
                width = np.maximum(0.02 * sp, foot)
                line = np.zeros(len(t))
                for a in (0, 2):
                    dist = np.abs((p[:, a] / sp + 0.5) % 1.0 - 0.5) * sp
                    line = np.maximum(line, np.clip(1.0 - dist / width, 0.0, 1.0))
                line *= np.clip(1.5 - foot / (0.25 * sp), 0.0, 1.0)
                col += 0.05 * line[:, None]
            # Fade the ground into the sky with distance: a soft horizon.
            fog = np.exp(-t / (4.0 * float(np.linalg.norm(L))))[:, None]
            base[self.hit] = np.clip(fog * col + (1.0 - fog) * bg, 0.0, 1.0)
            self.points = p
        keep = np.ones((H, W, 1))
        if settings.outline and settings.outline_opacity > 0:
            a = (settings.outline_opacity * outline_alpha(camera, L))[..., None]
            base = base * (1.0 - a) + np.asarray(settings.outline_color)[None, None, :] * a
            keep = 1.0 - a
        self.base = base
        self.keep = fog * keep[self.hit]
        self.fire_light = settings.fire_light
        self.exposure = settings.exposure

    def render(self, light=None) -> np.ndarray:
        """Backdrop (H, W, 3) float64 in [0, 1] for this frame.

        ``light``: ``None`` or ``(position (3,), power (3,))``, a point light
        standing in for the fire, which tints the ground around it.
        """
        if light is None or self.fire_light <= 0 or len(self.points) == 0:
            return self.base
        lp, power = light
        v = np.asarray(lp)[None, :] - self.points
        r2 = np.einsum("ij,ij->i", v, v) + 1.0  # +1 avoids the singularity
        cos = np.clip(v[:, 1] / np.sqrt(r2), 0.0, 1.0)
        irr = ((self.fire_light * 0.05 / (4.0 * np.pi)) * (cos / r2)[:, None]
               * np.asarray(power)[None, :])
        out = self.base.copy()
        out[self.hit] = np.minimum(out[self.hit] + self.keep * tone_map(irr, self.exposure), 1.0)
        return out


_CACHE: dict = {}


def get_backdrop(camera: Camera, settings, domain_size) -> Backdrop:
    """:class:`Backdrop` for this camera and settings, cached (a few entries)
    because a run renders many frames with the same view."""
    key = (
        tuple(camera.eye), tuple(camera.forward), tuple(camera.right), tuple(camera.up),
        camera.tan_h, camera.tan_v,
        camera.width, camera.height, tuple(np.asarray(domain_size, float)),
        settings.model_dump_json(include={
            "background", "ground", "ground_color", "ground_grid", "fire_light",
            "outline", "outline_color", "outline_opacity", "exposure",
        }),
    )
    bd = _CACHE.get(key)
    if bd is None:
        if len(_CACHE) >= 4:
            _CACHE.pop(next(iter(_CACHE)))
        bd = _CACHE[key] = Backdrop(camera, settings, domain_size)
    return bd


_EDGES = [
    (a, b)
    for a in range(8)
    for b in range(a + 1, 8)
    if bin(a ^ b).count("1") == 1  # corners differing in one coordinate
]


def outline_alpha(camera: Camera, domain_size) -> np.ndarray:
    """Coverage (H, W) float64 in [0, 1] of the 12 edges of the domain box,
    drawn about one pixel wide with bilinear anti-aliasing."""
    H, W = camera.height, camera.width
    L = np.asarray(domain_size, dtype=np.float64)
    corners = np.array([[(c >> 2) & 1, (c >> 1) & 1, c & 1] for c in range(8)], float) * L
    acc = np.zeros((H + 1) * (W + 1))
    near = 1e-3
    for a, b in _EDGES:
        pa, pb = corners[a], corners[b]
        # Clip the edge to the part in front of the eye.
        da = (pa - camera.eye) @ camera.forward
        db = (pb - camera.eye) @ camera.forward
        if da < near and db < near:
            continue
        if da < near:
            pa = pa + (pb - pa) * (near - da) / (db - da)
        elif db < near:
            pb = pb + (pa - pb) * (near - db) / (da - db)
        ends, _ = camera.project(np.stack([pa, pb]))
        length = float(np.linalg.norm(ends[1] - ends[0]))
        n = int(min(max(2.0 * length, 2), 4 * (H + W)))
        s = np.linspace(0.0, 1.0, n)[:, None]
        pts, _ = camera.project(pa + s * (pb - pa))
        x = pts[:, 0] - 0.5
        y = pts[:, 1] - 0.5
        ok = (x > -1) & (x < W) & (y > -1) & (y < H)
        x, y = x[ok], y[ok]
        x0 = np.floor(x).astype(np.int64)
        y0 = np.floor(y).astype(np.int64)
        fx, fy = x - x0, y - y0
        # Each sample deposits its spacing in pixels, so a line accumulates
        # about one unit of coverage per pixel of length.
        step_px = length / max(n - 1, 1)
        for ox, oy, w in ((0, 0, (1 - fx) * (1 - fy)), (1, 0, fx * (1 - fy)),
                          (0, 1, (1 - fx) * fy), (1, 1, fx * fy)):
            xi, yi = x0 + ox, y0 + oy
            good = (xi >= 0) & (xi < W) & (yi >= 0) & (yi < H)
            np.add.at(acc, yi[good] * (W + 1) + xi[good], w[good] * step_px)
    return np.clip(acc.reshape(H + 1, W + 1)[:H, :W], 0.0, 1.0)
