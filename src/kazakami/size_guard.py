"""Size guards: refuse work that cannot fit, before it starts, instead of letting the kernel kill
it half-way. Each guard raises `TooLarge` (bad input, exit 2) with the estimate, what is
available, and how to override (`--no-size-check`) where the estimate might be wrong.

Reusable by every command that sizes memory or files up front: `check_memory(bytes, what)`,
`check_disk(folder, bytes, what)`, `check_image(width, height, what)`.
"""

from __future__ import annotations

import math
import os
import shutil
from pathlib import Path

OVERRIDE_FLAG = "--no-size-check"
BYTES_PER_PARTICLE = 250  # a run's memory: measured 237-241 B above the baseline on Fig. 9(a)
#                           (docs/performance.md)
FRAME_BYTES_PER_PARTICLE = 42  # a frame file: 3+3+1+1 float32, uint8, int64, bool (io/frames.py)
CHECKPOINT_BYTES_PER_PARTICLE = 100  # float64 state of io/checkpoint.py, rounded up
IMAGE_BYTES_PER_PIXEL = 64  # float32 buffers of the ray marcher and the image, rounded up
MAX_IMAGE_SIDE = 16384  # pixels; the [render] table allows 8192 per side


class TooLarge(ValueError):
    """Work that would not fit in memory or on the disk."""


def _gib(n: float) -> str:
    return f"{n / 2**30:,.1f} GiB"


def _bytes(n) -> float:
    """`n` as a float (an integer past the floats is infinite)."""
    try:
        return float(n)
    except OverflowError:
        return math.inf


def available_memory() -> int:
    """Bytes the system can give without swapping (`MemAvailable`), or the physical memory."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def free_disk(folder: Path) -> int:
    """Free bytes on the file system that holds `folder` (or its nearest existing parent)."""
    folder = Path(folder).absolute()
    while not folder.exists():
        folder = folder.parent
    return shutil.disk_usage(folder).free


def check_memory(need: float, what: str, override: str | None = OVERRIDE_FLAG) -> None:
    """Refuse `need` bytes of memory when more than the machine has available."""
    have, need = available_memory(), _bytes(need)
    if need > have:
        hint = f"; {override} runs it anyway" if override else ""
        raise TooLarge(f"{what}: needs about {_gib(need)} of memory, but {_gib(have)} is "
                       f"available; make it smaller{hint}")


def check_disk(folder: Path, need: float, what: str, override: str | None = OVERRIDE_FLAG) -> None:
    """Refuse writing about `need` bytes into `folder` when its disk has less free."""
    have, need = free_disk(folder), _bytes(need)
    if need > have:
        hint = f"; {override} runs it anyway" if override else ""
        raise TooLarge(f"{what}: needs about {_gib(need)} of disk in {folder}, but {_gib(have)} "
                       f"is free; make it smaller or choose another folder{hint}")


def check_image(width: int, height: int, what: str, copies: int = 1) -> None:
    """Refuse an image beyond `MAX_IMAGE_SIDE` per side or beyond the available memory."""
    if max(width, height) > MAX_IMAGE_SIDE:
        raise TooLarge(f"{what}: {width} x {height} pixels; valid: at most {MAX_IMAGE_SIDE} "
                       "pixels per side")
    check_memory(float(width) * height * IMAGE_BYTES_PER_PIXEL * copies,
                 f"{what} ({width} x {height} pixels)", override=None)


def check_run(scene, out: Path, particles: int, frames: int) -> None:
    """A run of `particles` (air, wall and every flame) writing `frames` more frames into `out`."""
    check_memory(particles * BYTES_PER_PARTICLE,
                 f"scene {scene.scene.name} ({_count(particles)} particles)")
    check_disk(out, particles * (frames * FRAME_BYTES_PER_PARTICLE
                                 + 2 * CHECKPOINT_BYTES_PER_PARTICLE),
               f"scene {scene.scene.name} ({_count(frames)} frames of {_count(particles)} "
               "particles)")


def _count(n: int) -> str:
    return f"{n:,}" if n < 10**12 else f"{_bytes(n):.3g}"
