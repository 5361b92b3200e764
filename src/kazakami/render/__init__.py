"""Volume rendering of kazakami runs: frames -> PNGs, movie, contact sheets.

A frame file ``OUT/frames/frame_NNNNNN.npz`` holds ``position`` (N,3) f32,
``velocity`` (N,3) f32, ``temperature`` (N,) f32 K, ``radius`` (N,) f32,
``kind`` (N,) u8 (0 air, 1 flame, 2 wall), ``id`` (N,) i64, ``pending``
(N,) bool and the scalars ``time``, ``step`` and ``domain_size`` (3,).

Pipeline per frame (see the modules):
  :mod:`.splat`     flame (and optionally hot-air) particles -> voxel grid of
                    absorbing and emitting volume fraction and temperature
  :mod:`.colormap`  temperature -> emitted radiance ramp, tone curve
  :mod:`.raymarch`  emission-absorption ray marching (numba, parallel)
  :mod:`.backdrop`  sky, ground plane, domain outline
Public API:

  render_frame(frame_dict_or_path, settings, domain_size) -> (H, W, 3) uint8
  render_run(out_dir, settings=None, frames=None, width=None, height=None,
             movie=True, progress=True) -> list[Path]
  contact_sheet(run_dirs, frames, output, ...) -> Path
"""

from ..io.run_reader import list_frames, load_frame, read_run
from ..scene.render_settings import CameraSettings, RenderSettings
from .errors import RenderError
from .frame import render_frame
from .movie import write_movie
from .run import render_run
from .sheet import contact_sheet

__all__ = [
    "CameraSettings",
    "RenderError",
    "RenderSettings",
    "contact_sheet",
    "list_frames",
    "load_frame",
    "read_run",
    "render_frame",
    "render_run",
    "write_movie",
]
