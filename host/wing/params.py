"""The wing's parameter file (TOML): typed, validated, every value with its unit in its name."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from sewt.errors import UserError

DEFAULT_FILE = Path(__file__).resolve().parent / "wing_default.toml"


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Flow(_Section):
    velocity_m_s: float = Field(gt=0, le=150)
    density_kg_m3: float = Field(gt=0, le=2)


class Geometry(_Section):
    semispan_m: float = Field(gt=0)
    root_chord_m: float = Field(gt=0)
    tip_chord_m: float = Field(gt=0)
    elastic_axis_x_c: float = Field(ge=0, le=1)
    aero_center_x_c: float = Field(ge=0, le=1)
    n_strips: int = Field(ge=8, le=400)


class Aero(_Section):
    cl_alpha_per_rad: float = Field(gt=0, le=7)
    wagner_a: list[float] = Field(min_length=2, max_length=2)
    wagner_b: list[float] = Field(min_length=2, max_length=2)
    kussner_a: list[float] = Field(min_length=2, max_length=2)
    kussner_b: list[float] = Field(min_length=2, max_length=2)

    @model_validator(mode="after")
    def _lags(self) -> Aero:
        if min(self.wagner_b + self.kussner_b) <= 0:
            raise ValueError("lag rates wagner_b and kussner_b must be positive")
        if sum(self.wagner_a) >= 1 or abs(sum(self.kussner_a) - 1.0) > 1e-9:
            raise ValueError("need sum(wagner_a) < 1 and sum(kussner_a) = 1 (ψ(0) = 0)")
        return self


class Mode(_Section):
    name: str
    kind: Literal["bending", "torsion"]
    index: int = Field(ge=1, le=3)
    frequency_hz: float = Field(gt=0, le=500)
    damping_ratio: float = Field(ge=0, le=0.2)


class Structure(_Section):
    mass_per_span_root_kg_m: float = Field(gt=0)
    mass_per_span_tip_kg_m: float = Field(gt=0)
    radius_of_gyration_c: float = Field(gt=0, le=1)
    modes: list[Mode] = Field(min_length=3, max_length=5)


class Flaps(_Section):
    y_start_m: list[float] = Field(min_length=4, max_length=4)
    y_end_m: list[float] = Field(min_length=4, max_length=4)
    chord_fraction: float = Field(gt=0, lt=1)
    cl_delta_per_rad: float = Field(gt=0, le=6)
    cm_delta_per_rad: float = Field(le=0, ge=-2)
    actuator_time_constant_s: float = Field(gt=0, le=0.1)
    delay_s: float = Field(ge=0, le=0.02)

    @model_validator(mode="after")
    def _spans(self) -> Flaps:
        for i, (a, b) in enumerate(zip(self.y_start_m, self.y_end_m, strict=True)):
            if not 0 <= a < b:
                raise ValueError(f"flap{i + 1}: need 0 <= y_start_m < y_end_m (got {a}, {b})")
        return self


class Sensors(_Section):
    y_m: list[float] = Field(min_length=4, max_length=4)
    x_c: list[float] = Field(min_length=4, max_length=4)


class Gust(_Section):
    harmonic_amplitude_m_s: float = Field(gt=0, le=10)


class WingParams(_Section):
    flow: Flow
    geometry: Geometry
    aero: Aero
    structure: Structure
    flaps: Flaps
    sensors: Sensors
    gust: Gust

    @model_validator(mode="after")
    def _inside(self) -> WingParams:
        span = self.geometry.semispan_m
        if max(self.flaps.y_end_m) > span or max(self.sensors.y_m) > span:
            raise ValueError(f"flaps and sensors must lie within the semispan ({span} m)")
        return self


def load_params(path: str | Path | None = None) -> WingParams:
    p = Path(path) if path is not None else DEFAULT_FILE
    if not p.is_file():
        raise UserError(f"{p}: wing parameter file not found")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"{p}: not valid TOML: {exc}") from None
    try:
        return WingParams.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        key = ".".join(str(k) for k in err["loc"]) or "<file>"
        msg = err["msg"].removeprefix("Value error, ")
        raise UserError(f"{p}: {key}: {msg}") from None
