"""Temperature colour ramp and the tone curve.

The ramp maps temperature (K) to *linear* emitted radiance (RGB, unbounded).
For speed the kernels use a lookup table sampled uniformly in temperature.
The tone curve ``1 - exp(-exposure * L)`` per channel saturates bright
channels first, so very hot (red + green + blue large) emission turns
white-yellow while cooler emission keeps its orange/red hue.
"""

from __future__ import annotations

import numpy as np

LUT_SIZE = 1024


def ramp_lut(ramp, size: int = LUT_SIZE) -> tuple[np.ndarray, float, float]:
    """Sample a ramp of [T, r, g, b] stops.

    Returns ``(lut, t_min, t_max)`` with ``lut`` (size, 3) float32 of linear
    radiance at temperatures ``linspace(t_min, t_max, size)``; temperatures
    outside [t_min, t_max] clamp to the end entries.
    """
    stops = np.asarray(ramp, dtype=np.float64)
    if stops.ndim != 2 or stops.shape[1] != 4 or len(stops) < 2:
        raise ValueError("ramp must be a list of at least two [T, r, g, b] stops")
    t = np.linspace(stops[0, 0], stops[-1, 0], size)
    lut = np.stack([np.interp(t, stops[:, 0], stops[:, c]) for c in (1, 2, 3)], axis=1)
    return lut.astype(np.float32), float(stops[0, 0]), float(stops[-1, 0])


def tone_map(radiance: np.ndarray, exposure: float) -> np.ndarray:
    """Linear radiance (..., 3) -> display values in [0, 1) (same shape).

    Film-like exponential shoulder followed by a display gamma of 2.2.
    """
    mapped = -np.expm1(-exposure * np.maximum(radiance, 0.0))
    return mapped ** (1.0 / 2.2)
