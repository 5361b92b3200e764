"""Settings of the volume renderer: the ``[render]`` table of a scene file.

Every field has a default, so an empty ``[render]`` table (or none at all)
gives the standard look.  The scene schema includes :class:`RenderSettings`
as its ``render`` field, so a run's resolved ``scene.toml`` carries the
settings that were in force.  Command-line flags of ``kazakami render``
override individual fields (see :func:`RenderSettings.model_copy`).

Colours are display (sRGB-like) values in [0, 1], except the emission ramp,
whose colours are *linear radiance* and may exceed 1 (the exposure and the
tone curve map them to the screen).
"""

from __future__ import annotations

import itertools
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

from ..numbers import STRICT_NUMBERS, check_number

Vec3 = tuple[float, float, float]
Colour = tuple[float, float, float]

# Default emission ramp: temperature (K) -> linear RGB radiance per unit of
# flame volume fraction.  Shaped after the blackbody colour sequence (dull
# red -> orange -> yellow -> white) with brightness rising steeply with
# temperature, as real radiance does, so that cooling flames dim quickly
# and cold remains emit nothing and show only as absorbing smoke.
DEFAULT_RAMP: list[tuple[float, float, float, float]] = [
    (288.0, 0.0, 0.0, 0.0),
    (600.0, 0.0, 0.0, 0.0),
    (800.0, 0.30, 0.005, 0.0),
    (1000.0, 1.00, 0.045, 0.0),
    (1200.0, 2.20, 0.30, 0.02),
    (1400.0, 4.00, 1.20, 0.15),
    (1600.0, 7.00, 3.80, 1.00),
    (1800.0, 12.0, 9.00, 5.00),
]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", **STRICT_NUMBERS)

    _numbers = field_validator("*", mode="before")(check_number)


class CameraSettings(_Strict):
    """Pinhole camera.

    ``position`` / ``target`` of ``None`` mean automatic framing: the camera
    looks at the domain centre from the direction given by ``view`` and backs
    off until the whole box [0,Lx]x[0,Ly]x[0,Lz] fits in the picture.
    """

    view: Literal["front", "side", "top", "oblique"] = Field(
        "front",
        description="direction of the automatic framing: front = from the z- side "
        "looking toward +z (slightly from above), side = from the x- side looking "
        "toward +x, top = from above, oblique = from the front-left and above",
    )
    position: Vec3 | None = Field(None, description="eye position; None = automatic")
    target: Vec3 | None = Field(None, description="point looked at; None = domain centre")
    up: Vec3 = Field((0.0, 1.0, 0.0), description="up direction (y is up)")
    fov: float = Field(40.0, gt=1.0, lt=170.0, description="vertical field of view, degrees")
    margin: float = Field(1.06, ge=1.0, le=3.0, description="automatic framing slack factor")
    handedness: Literal["left", "right"] = Field(
        "left",
        description="left: image x follows world +x in the front view, as in the paper's "
        "figures (a left-handed view, z into the screen); right: what a physical camera at "
        "the eye would see (mirror image)",
    )


class RenderSettings(_Strict):
    """All settings of the renderer (the ``[render]`` table)."""

    width: int = Field(640, ge=8, le=8192, description="image width, pixels")
    height: int = Field(360, ge=8, le=8192, description="image height, pixels")
    camera: CameraSettings = Field(default_factory=CameraSettings)

    voxel_size: float = Field(0.3, gt=0.0, description="edge of a density voxel, length units")
    smoothing: int = Field(
        1, ge=0, le=8, description="binomial blur passes after splatting (each widens particles)"
    )
    step: float = Field(0.5, gt=0.05, le=2.0, description="ray-march step in voxel sizes")

    exposure: float = Field(
        1.2, gt=0.0, description="multiplies emitted radiance before the tone curve"
    )
    emission: float = Field(
        1.0, ge=0.0, description="emission strength per unit volume fraction and length"
    )
    extinction: float = Field(
        2.5, ge=0.0,
        description="absorption coefficient (1/length) of material at volume fraction 1",
    )
    ramp: list[tuple[float, float, float, float]] = Field(
        default_factory=lambda: list(DEFAULT_RAMP),
        description="emission colour ramp: [temperature K, r, g, b] stops (linear radiance), "
        "temperatures increasing; clamped outside the stops",
    )
    smoke_color: Colour = Field(
        (0.09, 0.08, 0.07), description="colour of ambient light scattered by opaque smoke"
    )

    background: Colour = Field((0.30, 0.34, 0.40), description="sky colour where rays meet nothing")
    ground: bool = Field(True, description="draw the ground plane y = 0")
    ground_color: Colour = Field((0.20, 0.19, 0.17), description="ground colour")
    ground_grid: float = Field(
        5.0, ge=0.0, description="spacing of faint ground grid lines; 0 = none"
    )
    fire_light: float = Field(
        1.0, ge=0.0, description="strength of the fire's glow on the ground; 0 = none"
    )
    outline: bool = Field(True, description="draw the domain box outline")
    outline_color: Colour = Field((1.0, 1.0, 1.0), description="outline colour")
    outline_opacity: float = Field(0.15, ge=0.0, le=1.0, description="outline opacity")

    hot_air: bool = Field(False, description="also splat hot air particles")
    hot_air_threshold: float = Field(
        60.0, ge=0.0, description="air counts as hot above ambient_temperature + this (K)"
    )
    hot_air_weight: float = Field(0.5, ge=0.0, description="emission weight of a hot air particle")
    hot_air_absorption: float = Field(
        0.0, ge=0.0, description="absorption weight of hot air (0 = clear hot air)"
    )
    ambient_temperature: float = Field(288.0, gt=0.0, description="T_a, kelvin")

    fps: float | None = Field(
        None, gt=0.0, description="movie frame rate; None = [scene] fps or 30"
    )
    movie_quality: int = Field(8, ge=1, le=10, description="imageio-ffmpeg quality, 10 = best")

    @field_validator("ramp")
    @classmethod
    def _check_ramp(cls, ramp: list[tuple[float, float, float, float]]):
        if len(ramp) < 2:
            raise ValueError("ramp needs at least two [temperature, r, g, b] stops")
        temps = [s[0] for s in ramp]
        if any(b <= a for a, b in itertools.pairwise(temps)):
            raise ValueError("ramp temperatures must be strictly increasing")
        if any(c < 0 for s in ramp for c in s[1:]):
            raise ValueError("ramp colours must be non-negative")
        return ramp

    @field_validator("smoke_color", "background", "ground_color", "outline_color")
    @classmethod
    def _check_colour(cls, c: Colour):
        if any(not 0.0 <= v <= 1.0 for v in c):
            raise ValueError("colour components must lie in [0, 1]")
        return c
