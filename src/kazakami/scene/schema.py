"""The scene file schema (SPEC §7): one pydantic model per TOML table.

Every key has the paper's default (§6.2) and its meaning beside it, so this file is the
reference for scene keys. Unknown keys and bad values are errors that name the key path.
"""

from __future__ import annotations

import math
import sys
from typing import Annotated, Literal

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    field_validator,
    model_validator,
)

from ..faces import FACE_NAMES, PARTNER
from ..numbers import STRICT_NUMBERS, check_number
from .render_settings import RenderSettings

SCHEMA_VERSION = 1


def _vec3(value):
    """Accept exactly three numbers (the error names what came instead)."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
        raise ValueError(f"expected 3 numbers, got {type(value).__name__} {value!r}")
    if len(value) != 3:
        raise ValueError(f"expected 3 numbers, got {len(value)}")
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ValueError(f"expected 3 numbers, got {v!r} among them")
        try:
            finite = math.isfinite(v)
        except OverflowError:  # an integer past the floats
            finite = False
        if not finite:
            raise ValueError(f"expected 3 finite numbers, got {v!r} among them")
        out.append(float(v))
    return tuple(out)


Vec3 = Annotated[tuple[float, float, float], BeforeValidator(_vec3)]
Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]


class _Table(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_default=True, **STRICT_NUMBERS)

    _numbers = field_validator("*", mode="before")(check_number)  # finite, not bool or text


class SceneInfo(_Table):
    """`[scene]`: what the run is and how long it lasts."""

    name: str = "untitled"
    description: str = ""
    duration: Positive = 10.0  # simulated seconds
    fps: Positive = 30.0  # output frames per simulated second
    seed: Annotated[int, Field(ge=0)] = 1  # seeds settle, explosions, inflow: same seed, same run

    @model_validator(mode="after")
    def _frames_countable(self):
        if not math.isfinite(self.duration * self.fps):
            raise ValueError(f"duration x fps: {self.duration} x {self.fps} frames is not a "
                             "number; valid: a finite count of frames")
        return self


class Domain(_Table):
    """`[domain]`: the box [0, Lx] x [0, Ly] x [0, Lz], rounded to whole spacings (§4.2)."""

    size: Vec3

    @model_validator(mode="after")
    def _positive(self):
        for axis, v in zip("xyz", self.size):
            if v <= 0:
                raise ValueError(f"size: every length must be > 0, got {axis} = {v}")
        return self


class Air(_Table):
    """`[air]`: the ambient gas and its initial state (§3, §4.2)."""

    mass: Positive = 0.025  # m_air
    temperature: Positive = 288.0  # T_a
    spacing_factor: Annotated[float, Field(gt=0, lt=1)] = 0.8  # c_dis: spacing 2 r_air c_dis
    velocity: Vec3 = (0.0, 0.0, 0.0)  # initial wind, applied after the settle
    settle: Literal["fire", "none"] = "fire"  # [choice] quiet packing first (§4)
    packing: Literal["fcc", "disordered"] = "fcc"  # the settle's start: a stable crystal, or
    #                                    the melting §4 lattice (kazakami.settle.packing)
    settle_tolerance: Positive = 0.01  # stop FIRE below this largest acceleration
    perturbation: NonNegative = 1e-3  # seeded displacement before the settle, in spacings
    jitter: NonNegative = 1e-6  # seeded displacement of the air at t = 0, in spacings: what
    #                            makes two seeds of a run differ (the lattice start has no other)

    @field_validator("spacing_factor")
    @classmethod
    def _second_neighbours_out_of_range(cls, v):
        if v * math.sqrt(2.0) < 1.0:  # the lattice's rest density assumes it (physics.terms)
            raise ValueError(f"{v} lets second neighbours (at s sqrt 2) interact; valid: "
                             "1/sqrt(2) = 0.7071 <= spacing_factor < 1")
        return v


class Model(_Table):
    """`[model]`: the explosion model of Takeshita et al. (§3, eq. 6–12)."""

    k: Positive = 0.003  # V = k m T (eq. 7)
    c_vis: NonNegative = 0.1  # viscosity (eq. 6)
    c_int: Positive = 15.0  # repulsion (eq. 9)
    c_buo: float = 0.5  # buoyancy (eq. 10); 0 in Fig. 9
    c_con: NonNegative = 0.5  # conduction (eq. 11)
    c_rad: NonNegative = 1000.0  # radiation (eq. 12)
    gravity: NonNegative = 9.8
    weight: Literal["linear", "mps"] = "linear"  # [choice] eq. 5 is lost
    # [choice] eq. 12's T_max, "the maximum temperature in the simulation": the hottest
    # source's temperature, a constant ("source"), or the hottest fluid particle of each step
    # ("current": the hottest flame always cools at c_rad, so flames fade once sources stop)
    t_max: Literal["source", "current"] = "source"


class Time(_Table):
    """`[time]`: adaptive step limits (SPEC §3)."""

    dt_max: Positive = 1.0 / 60.0
    cfl: Positive = 1.0  # dt <= cfl r_air / v_max
    c_acc: Positive = 0.5  # dt <= c_acc sqrt(r_air / a_max)
    c_stiff: Positive = 1.4  # dt <= c_stiff min sqrt(m / K)


class Face(_Table):
    """One face entry: `"wall"`, `"outflow"`, `"periodic"` or a table with an inflow rule."""

    type: Literal["wall", "outflow", "periodic"]
    inflow: Literal["fixed", "upwind"] | None = None

    @model_validator(mode="after")
    def _inflow_fits_type(self):
        if self.inflow is not None and self.type == "wall":
            raise ValueError("a wall face takes no inflow rule")
        if self.inflow == "upwind" and self.type != "outflow":
            raise ValueError('inflow = "upwind" needs type = "outflow"')
        return self


def _face(value):
    if isinstance(value, str):
        if value not in ("wall", "outflow", "periodic"):
            raise ValueError(
                f"expected \"wall\", \"outflow\", \"periodic\" or a table "
                f"{{ type = ..., inflow = \"fixed\" | \"upwind\" }}, got {value!r}"
            )
        return {"type": value}
    return value


FaceEntry = Annotated[Face, BeforeValidator(_face)]

# The paper's three settings (§6.1); the bottom is always a wall.
SETTINGS = {
    "inflow": {
        "y-": Face(type="wall"),
        "y+": Face(type="outflow"),
        **{f: Face(type="outflow", inflow="fixed") for f in ("x-", "x+", "z-", "z+")},
    },
    "periodic": {
        "y-": Face(type="wall"),
        "y+": Face(type="outflow"),
        **{f: Face(type="periodic", inflow="fixed") for f in ("x-", "x+", "z-", "z+")},
    },
    "upwind": {
        "y-": Face(type="wall"),
        **{f: Face(type="outflow", inflow="upwind") for f in ("y+", "x-", "x+", "z-", "z+")},
    },
}


SMOOTHED_EXCLUSION = 0.95  # measured: see docs/history/upwind.md
SMOOTHED_CAP = 1.1  # a safety net: the rule itself held 1.03-1.07 (docs/history/upwind.md)
FARFIELD_CAP = 1.05  # a diagonal wind fills the crystal to 1.076 in its first second otherwise
FARFIELD_IMPEDANCE = 1.0  # the outside air's own rho c (docs/history/upwind.md, issue 25)


class Upwind(_Table):
    """`[boundary.upwind]`: the upwind inflow rule (§5)."""

    variant: Literal["farfield", "smoothed", "paper"] = "farfield"
    c_near: Positive = 3.0  # candidates within c_near r of the face
    c_dens: Positive = 1.2  # ... with number density below c_dens rho_0
    v_min: NonNegative = 1.0  # ... moving inward faster than v_min
    # exclusion radius in units of 2 r c_dis; default 1 for "paper", 0.95 for the others
    exclusion: Annotated[float, Field(gt=0, le=2)] | None = None
    # count ceiling in units of N_air_init; default 1 for "paper", 1.05 for "farfield", 1.1
    # for "smoothed"
    cap: Annotated[float, Field(ge=1, le=1.5)] | None = None
    # the outside air's resistance at the faces in units of its acoustic impedance rho c;
    # default 1 for "farfield", 0 (none) for the others (kazakami.boundaries.impedance)
    impedance: NonNegative | None = None
    # where the impedance leaves hot gas alone: "top", rising through y+ under buoyancy;
    # "any" (default), also leaving through any face faster than v_min
    # (kazakami.boundaries.impedance); written out only where there is an impedance
    hot_exit: Literal["top", "any"] | None = None

    @property
    def impedance_factor(self) -> float:
        if self.impedance is not None:
            return self.impedance
        return FARFIELD_IMPEDANCE if self.variant == "farfield" else 0.0

    @property
    def hot_exit_mode(self) -> str:
        return self.hot_exit or "any"

    @property
    def exclusion_factor(self) -> float:
        if self.exclusion is not None:
            return self.exclusion
        return 1.0 if self.variant == "paper" else SMOOTHED_EXCLUSION

    @property
    def cap_factor(self) -> float:
        if self.cap is not None:
            return self.cap
        return {"paper": 1.0, "farfield": FARFIELD_CAP}.get(self.variant, SMOOTHED_CAP)


class FixedInflow(_Table):
    """`[boundary.inflow]`: fixed inflow (§6.1 setting 1)."""

    speed: Positive = 1.0  # along the inward normal
    tries: Annotated[int, Field(ge=1)] = 10  # [choice] positions tried to keep clear


class Boundary(_Table):
    """`[boundary]`: one entry per face, or `setting` for one of the paper's three (§6.1)."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True, validate_default=True)

    setting: Literal["inflow", "periodic", "upwind"] = "upwind"
    x_minus: FaceEntry | None = Field(None, alias="x-")
    x_plus: FaceEntry | None = Field(None, alias="x+")
    y_minus: FaceEntry | None = Field(None, alias="y-")
    y_plus: FaceEntry | None = Field(None, alias="y+")
    z_minus: FaceEntry | None = Field(None, alias="z-")
    z_plus: FaceEntry | None = Field(None, alias="z+")
    upwind: Upwind = Upwind()
    inflow: FixedInflow = FixedInflow()

    @property
    def faces(self) -> dict[str, Face]:
        """Face name -> rule: the setting's faces, overridden by explicit entries."""
        explicit = {
            "x-": self.x_minus, "x+": self.x_plus, "y-": self.y_minus,
            "y+": self.y_plus, "z-": self.z_minus, "z+": self.z_plus,
        }
        base = SETTINGS[self.setting]
        return {f: explicit[f] if explicit[f] is not None else base[f] for f in FACE_NAMES}

    @model_validator(mode="after")
    def _periodic_pairs(self):
        faces = self.faces
        for f, rule in faces.items():
            if rule.type == "periodic" and faces[PARTNER[f]].type != "periodic":
                raise ValueError(
                    f"face {f!r} is periodic but its partner {PARTNER[f]!r} is "
                    f"{faces[PARTNER[f]].type!r}: periodic faces come in pairs"
                )
        return self


class Explosion(_Table):
    """`[[explosion]]`: a flame source (§6) making `count` flames at a uniform rate over time
    (`kazakami.explosions`)."""

    position: Vec3  # centre of the emission ball
    mode: Literal["ignite", "insert"] = "ignite"  # turn the nearest air into flames, or add
    #                                                flames at random points of the ball
    ignition_time: NonNegative = 0.05  # "ignite": seconds a new flame takes to heat up
    radius: Positive = 1.0
    start: NonNegative = 0.0
    duration: Positive = 1.0
    count: Annotated[int, Field(gt=0)] = 10000
    temperature: Positive = 1800.0
    mass: Positive = 0.025
    velocity: Vec3 = (0.0, 0.0, 0.0)
    # who gets `velocity`: the new flames only ("flames"), or also, at every step while the
    # source emits, all the gas inside its ball, air and flames alike ("jet": a nozzle that
    # keeps pushing, so that the flow is fed for as long as the source lasts)
    drive: Literal["flames", "jet"] = "flames"


class Output(_Table):
    """`[output]`: how much a run writes (kazakami.io.frames: frame layout and sizes)."""

    checkpoint_every: Annotated[int, Field(ge=1)] = 10  # frames between checkpoints
    # flames go into every frame; air, walls and pending inflow into frame 0, every
    # air_every-th frame and the last one (1: every frame holds every particle)
    air_every: Annotated[int, Field(ge=1)] = 10
    compress: bool = True  # deflate-compressed frame files


class Scene(_Table):
    """A whole scene file."""

    schema_version: Literal[1] = SCHEMA_VERSION
    scene: SceneInfo = SceneInfo()
    domain: Domain
    air: Air = Air()
    model: Model = Model()
    time: Time = Time()
    boundary: Boundary = Boundary()
    explosion: list[Explosion] = []
    output: Output = Output()
    render: RenderSettings = RenderSettings()

    @model_validator(mode="after")
    def _explosions_inside(self):
        for i, e in enumerate(self.explosion):
            for axis, p, L in zip("xyz", e.position, self.domain.size):
                if not 0.0 <= p <= L:
                    raise ValueError(
                        f"explosion[{i}].position: {axis} = {p} is outside the domain "
                        f"[0, {L}]"
                    )
        return self

    @model_validator(mode="after")
    def _air_radius_representable(self):
        volume = 3.0 * self.model.k * self.air.mass * self.air.temperature / (4.0 * math.pi)
        if not sys.float_info.min <= volume < math.inf:  # a spacing 2 r c_dis of 0 or inf
            raise ValueError(f"air.mass: the air radius (3 k m T / 4 pi)^(1/3) of mass "
                             f"{self.air.mass}, k {self.model.k} and temperature "
                             f"{self.air.temperature} is not a positive number; valid: "
                             "values whose product is a normal float")
        return self

    @model_validator(mode="after")
    def _explosions_fit(self):
        for i, e in enumerate(self.explosion):
            if e.radius > max(self.domain.size):
                raise ValueError(
                    f"explosion[{i}].radius: {e.radius} is larger than the domain (longest side "
                    f"{max(self.domain.size)}), so nearly every flame would be emitted outside it")
        return self

    def to_toml_dict(self) -> dict:
        """The resolved scene, every default filled in, in scene-file form."""
        d = self.model_dump(mode="json", by_alias=True, exclude_none=True)
        faces = {}
        for name, rule in self.boundary.faces.items():
            faces[name] = (rule.type if rule.inflow is None
                           else {"type": rule.type, "inflow": rule.inflow})
        upwind = self.boundary.upwind  # the variant's defaults, resolved, in field order
        resolved = d["boundary"]["upwind"] | {"exclusion": upwind.exclusion_factor,
                                              "cap": upwind.cap_factor,
                                              "impedance": upwind.impedance_factor}
        if upwind.impedance_factor > 0:
            resolved["hot_exit"] = upwind.hot_exit_mode
        d["boundary"] = {"setting": self.boundary.setting, **faces,
                         "upwind": {k: resolved[k] for k in Upwind.model_fields if k in resolved},
                         "inflow": d["boundary"]["inflow"]}
        if not d["explosion"]:
            del d["explosion"]
        return d
