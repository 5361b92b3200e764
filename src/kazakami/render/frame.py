"""Rendering one frame: splat -> shade -> ray march -> composite."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..io.run_reader import load_frame
from ..scene.render_settings import RenderSettings
from .backdrop import get_backdrop
from .camera import make_camera
from .colormap import ramp_lut, tone_map
from .errors import RenderError
from .raymarch import BLOCK, march
from .splat import MARGIN, make_grid, particle_block, particle_weights, shade, smooth, splat


def render_frame(frame, settings: RenderSettings | None = None, domain_size=None) -> np.ndarray:
    """Render one frame.

    ``frame``: a dict with the frame-file fields (``position`` (N,3),
    ``temperature`` (N,), ``radius`` (N,), ``kind`` (N,), optionally
    ``domain_size`` (3,)) or a path to a ``frame_NNNNNN.npz`` file.
    ``domain_size`` (3,) overrides the frame's own.  Returns the image as
    (height, width, 3) uint8.
    """
    if isinstance(frame, (str, os.PathLike)):
        frame = load_frame(Path(frame))
    settings = settings or RenderSettings()
    if domain_size is None:
        if "domain_size" not in frame:
            raise RenderError("frame has no domain_size; pass domain_size")
        domain_size = frame["domain_size"]
    L = np.asarray(domain_size, dtype=np.float64).reshape(3)
    W, H = settings.width, settings.height

    try:
        grid = make_grid(L, settings.voxel_size, MARGIN + settings.smoothing)
    except ValueError as exc:
        raise RenderError(str(exc)) from None
    camera = make_camera(settings.camera, L, W, H)

    pos, w_abs, w_emit, temp = particle_weights(frame, settings, grid.voxel)
    g = splat(pos, w_abs, w_emit, temp, grid)
    smooth(g, grid, pos, settings.smoothing)
    lut, t_min, t_max = ramp_lut(settings.ramp)
    region = particle_block(grid, pos, settings.smoothing)
    shaded = shade(g, lut, t_min, t_max, settings.emission, grid, BLOCK, region)

    light = None
    if shaded is not None:
        lo, hi = shaded.lo, shaded.hi
        # Trilinear samples are non-zero up to one voxel beyond the outermost
        # non-empty voxel centres.
        box_lo = np.maximum(grid.origin + (lo - 0.5) * grid.voxel, grid.origin)
        box_hi = np.minimum(grid.origin + (hi + 1.5) * grid.voxel, grid.upper)
        emitted, scattered, trans = march(
            g, shaded.occupancy, grid, box_lo, box_hi, camera, settings.step, settings.extinction,
            settings.smoke_color, settings.ground,
        )
        if shaded.power.sum() > 0:
            light = (shaded.centroid, shaded.power)
    else:
        emitted = np.zeros((H, W, 3), np.float32)
        scattered = np.zeros((H, W, 3), np.float32)
        trans = np.ones((H, W), np.float32)

    back = get_backdrop(camera, settings, L).render(light)

    img = (tone_map(emitted.astype(np.float64), settings.exposure) + scattered
           + trans[..., None] * back)
    return np.round(np.clip(img, 0.0, 1.0) * 255.0).astype(np.uint8)
