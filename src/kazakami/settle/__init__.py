"""The atmosphere settle: a quiet packing of the air before t = 0 (`atmosphere`), minimised
with FIRE (`engine`, on the neighbour-list forces of `kernels`) from a start packing
(`packing`), cached by its inputs (`cache`)."""

from .atmosphere import (
    SettleResult,
    default_cache_dir,
    open_faces,
    pair_pass_accelerations,
    settle_atmosphere,
)
from .atmosphere import _inputs as _inputs  # the cache key; the tests check it
from .engine import FireParams, Relaxer, RelaxResult

__all__ = [
    "FireParams",
    "RelaxResult",
    "Relaxer",
    "SettleResult",
    "default_cache_dir",
    "open_faces",
    "pair_pass_accelerations",
    "settle_atmosphere",
]
