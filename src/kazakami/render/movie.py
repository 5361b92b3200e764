"""H.264 movie from rendered frames, through imageio + imageio-ffmpeg.

The imageio-ffmpeg wheel ships its own ffmpeg binary, so no system ffmpeg
is needed.
"""

from __future__ import annotations

from pathlib import Path

import imageio.v2 as imageio
import imageio.v3 as iio
import numpy as np


def _even(img: np.ndarray) -> np.ndarray:
    """Pad an (H, W, 3) image by edge replication to even H and W, which
    yuv420p H.264 requires (imageio would otherwise rescale to multiples of 16)."""
    h, w = img.shape[:2]
    return np.pad(img, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge") if (h % 2 or w % 2) else img


def write_movie(images, path, fps: float = 30.0, quality: int = 8) -> Path:
    """Write ``images`` (iterable of (H, W, 3) uint8 arrays or PNG paths, all
    the same size) as an H.264 MP4 at ``path``.  The file is written under a
    temporary name and renamed, so a reader never sees a half-written movie."""
    path = Path(path)
    tmp = path.with_name("." + path.stem + ".partial" + path.suffix)
    writer = imageio.get_writer(
        str(tmp),
        format="FFMPEG",
        mode="I",
        fps=float(fps),
        codec="libx264",
        quality=quality,
        pixelformat="yuv420p",
        macro_block_size=1,
        ffmpeg_log_level="error",
    )
    n = 0
    try:
        for item in images:
            img = iio.imread(item) if isinstance(item, (str, Path)) else item
            writer.append_data(_even(np.asarray(img, dtype=np.uint8)[..., :3]))
            n += 1
    except BaseException:  # a failure or a Ctrl-C leaves no partial movie behind
        writer.close()
        tmp.unlink(missing_ok=True)
        raise
    writer.close()
    if n == 0:
        tmp.unlink(missing_ok=True)
        raise ValueError("no images for the movie")
    tmp.replace(path)
    return path
