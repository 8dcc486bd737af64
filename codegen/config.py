"""One typed, validated configuration for every block, with the paper's values as defaults.

Degrees appear only here and at the CLI (the keys say `_deg`); everything handed to the
blocks is SI. A bad file gets one line naming file, line, key, value and what is allowed.
"""

from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from sewt.errors import UserError

DEG = math.pi / 180.0

Positive = Annotated[float, Field(gt=0)]


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Timing(_Section):
    ts_s: float = Field(0.001, gt=0, le=0.01, description="fixed step of the 1 kHz loop")


class Pilot(_Section):
    """Pilot command model, paper §5.1 / Fig. 8."""

    rcah_limit_deg: float = Field(35.0, gt=0, lt=90, description="RCAH range ±")
    bank_limit_deg: float = Field(60.0, gt=0, lt=90, description="hard bank-angle limit ±")
    stick_rate_limit_deg_s: float = Field(15.0, gt=0, le=90, description="stick rate limit ±")
    blend_band_deg: float = Field(
        2.0, gt=0, le=10, description="width of the smooth RCAH→attitude blend past the RCAH range"
    )

    @model_validator(mode="after")
    def _ordered(self) -> Pilot:
        if self.rcah_limit_deg + self.blend_band_deg >= self.bank_limit_deg:
            raise ValueError(
                "rcah_limit_deg + blend_band_deg must be below bank_limit_deg "
                f"(got {self.rcah_limit_deg} + {self.blend_band_deg} >= {self.bank_limit_deg})"
            )
        return self


class Reference(_Section):
    """Second-order reference model with rate feed-forward, §5.1, written as a command
    filter whose demanded rate is saturated at the stick rate limit (docs/control_law.md)."""

    omega0_rad_s: float = Field(2.0, gt=0, le=50)
    zeta: float = Field(0.8, gt=0, le=2)
    accel_limit_deg_s2: float = Field(
        30.0, gt=0, le=1000,
        description="limit of the reference roll acceleration: its feed-forward moment "
        "(1/2 J k a = 8 N*m at 30 deg/s^2) stays inside the flap authority in a stick reversal",
    )


class Engagement(_Section):
    """Bumpless engagement (docs/control_law.md): fade-in times after the controller engages."""

    fade_s: float = Field(
        1.0, ge=0.001, le=10,
        description="the inner-loop inputs fade in over this time after engagement (smoothstep)",
    )
    stick_fade_s: float = Field(
        2.0, ge=0.001, le=10,
        description="the stick authority fades in over this time after engagement (smoothstep)",
    )
    gla_fade_s: float = Field(
        1.0, ge=0.001, le=10,
        description="the GLA acceleration feedback fades in (and out) over this time",
    )


class ErrorController(_Section):
    """PID through one common integrator (Fig. 9). Defaults place the error poles at (s+1)^3:
    slow enough for the robust inner loop (W_ref at 10 rad/s) to leave phase margin."""

    k_rate_1_s: float = Field(3.0, ge=0, le=1e3, description="rate error gain (D on angle)")
    k_angle_1_s2: float = Field(3.0, ge=0, le=1e4, description="angle error gain")
    k_int_1_s3: float = Field(1.0, ge=0, le=1e5, description="integral of angle error gain")
    integrator_limit_rad_s2: float = Field(
        2.0, gt=0, le=100, description="clamp of the common integrator (anti-windup-ready)"
    )
    ideal_omega_rad_s: float | None = Field(
        None, ge=0.1, le=200,
        description="W_ref of the inner loop the errors are taken against (default: the "
        "design file's weights ref_omega_rad_s, else 10)",
    )
    ideal_zeta: float | None = Field(
        None, ge=0.1, le=2, description="damping of that W_ref (default: ref_zeta, else 0.7)"
    )


class ControlInterface(_Section):
    """Eq. 8: M_x,cmd,WT = 1/2 * J_xx,WT * k_WT-AC * pdot_cmd,AC."""

    jxx_wt_kgm2: float = Field(
        1.2288, gt=0, description="roll inertia at tunnel scale (J_xx,AC / 25^5, Froude scale 1:25)"
    )
    k_wt_ac: float = Field(25.0, gt=0, description="roll-acceleration scale AC → WT (1/n for 1:n)")


class InnerLoop(_Section):
    """Inner-loop integrated controller, §5.2."""

    design_file: str = Field(
        "robust",
        description="a shipped design by name (codegen/designs/NAME_inner_loop.json) or a path",
    )
    flap_limit_deg: float = Field(15.0, gt=0, le=30)
    flap_rate_limit_deg_s: float = Field(500.0, gt=0, le=5000)


class SimInterface(_Section):
    """§4.3: balance roll moment, tunnel scale → aircraft scale, both wings."""

    moment_scale_wt_to_ac: float = Field(390625.0, gt=0, description="25^4 for Froude scale 1:25")
    n_wings: float = Field(2.0, ge=1, le=2, description="2: the second wing mirrors the first")


class RollSim(_Section):
    """Eqs. 5–6 with the roll damping and other-component moment of §4.1."""

    jxx_kgm2: float = Field(1.2e7, gt=0)
    jzz_kgm2: float = Field(2.0e7, gt=0)
    jzx_kgm2: float = Field(0.0)
    roll_damping_nms_rad: float = Field(
        -1.5e6, le=0, description="L_p: roll damping of the whole aircraft (not in the tunnel)"
    )
    m_other_nm: float = Field(0.0, description="roll moment of fuselage and empennage")

    @model_validator(mode="after")
    def _positive_definite(self) -> RollSim:
        if self.jxx_kgm2 * self.jzz_kgm2 <= self.jzx_kgm2**2:
            raise ValueError(
                "inertia must be positive definite: jxx_kgm2 * jzz_kgm2 > jzx_kgm2^2 "
                f"(got {self.jxx_kgm2} * {self.jzz_kgm2} <= {self.jzx_kgm2}^2)"
            )
        return self


class DaqChannel(_Section):
    scale: float = Field(description="engineering units per count", allow_inf_nan=False)
    offset: float = 0.0
    raw_min: int = -32768
    raw_max: int = 32767

    @model_validator(mode="after")
    def _nonzero(self) -> DaqChannel:
        if self.scale == 0:
            raise ValueError("scale must be non-zero")
        if self.raw_min >= self.raw_max:
            raise ValueError(
                f"raw_min must be below raw_max (got {self.raw_min} >= {self.raw_max})"
            )
        return self


def _acc() -> DaqChannel:
    return DaqChannel(scale=0.005)


class Daq(_Section):
    """Raw DAQ counts → SI. 16-bit signed channels by default (±163 N·m, ±163 m/s²)."""

    balance_mx: DaqChannel = DaqChannel(scale=0.005)
    acc1: DaqChannel = Field(default_factory=_acc)
    acc2: DaqChannel = Field(default_factory=_acc)
    acc3: DaqChannel = Field(default_factory=_acc)
    acc4: DaqChannel = Field(default_factory=_acc)
    can_layout: str = Field(
        "default", description="CAN frame layout: 'default' or a layout JSON from `sewt dbc import`"
    )


class Pwm(_Section):
    """Flap angle → pulse width. Narrow-pulse servos: 560 Hz leaves 1,785,714 ns per period."""

    frequency_hz: float = Field(560.0, gt=0, le=2000)
    neutral_ns: list[float] = Field([760000.0] * 4, min_length=4, max_length=4)
    gain_ns_per_rad: list[Positive] = Field([509295.8] * 4, min_length=4, max_length=4)
    direction: list[int] = Field([1, 1, 1, 1], min_length=4, max_length=4)
    min_ns: list[float] = Field([400000.0] * 4, min_length=4, max_length=4)
    max_ns: list[float] = Field([1120000.0] * 4, min_length=4, max_length=4)

    @model_validator(mode="after")
    def _fits(self) -> Pwm:
        period_ns = 1e9 / self.frequency_hz
        for i in range(4):
            ch = f"flap{i + 1}"
            if self.direction[i] not in (1, -1):
                raise ValueError(f"direction[{i}] ({ch}) must be 1 or -1, got {self.direction[i]}")
            if not self.min_ns[i] < self.neutral_ns[i] < self.max_ns[i]:
                raise ValueError(f"{ch}: need min_ns < neutral_ns < max_ns")
            if self.min_ns[i] <= 0 or self.max_ns[i] >= period_ns:
                raise ValueError(
                    f"{ch}: pulse range {self.min_ns[i]:.0f}–{self.max_ns[i]:.0f} ns does not fit "
                    f"the {period_ns:.0f} ns period at {self.frequency_hz:g} Hz"
                    + (" (standard 1000–2000 µs servo pulses do not fit; use narrow-pulse servos)"
                       if period_ns <= 2e6 else "")
                )
        return self


class Config(_Section):
    timing: Timing = Timing()
    pilot: Pilot = Pilot()
    reference: Reference = Reference()
    engagement: Engagement = Engagement()
    error_controller: ErrorController = ErrorController()
    control_interface: ControlInterface = ControlInterface()
    inner_loop: InnerLoop = InnerLoop()
    sim_interface: SimInterface = SimInterface()
    roll_sim: RollSim = RollSim()
    daq: Daq = Daq()
    pwm: Pwm = Pwm()

    source: str = Field("<defaults>", exclude=True)


def default_config() -> Config:
    return Config()


def load_config(path: str | Path | None) -> Config:
    """Load a TOML file over the defaults; raise UserError with one precise line on any fault."""
    if path is None:
        return Config()
    p = Path(path)
    if not p.is_file():
        raise UserError(f"{p}: config file not found")
    text = p.read_text(encoding="utf-8")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"{p}: not valid TOML: {exc}") from None
    try:
        cfg = Config.model_validate(data)
    except ValidationError as exc:
        raise UserError(_describe(p, text, data, exc)) from None
    return cfg.model_copy(update={"source": str(p)})


def _describe(path: Path, text: str, data: dict[str, Any], exc: ValidationError) -> str:
    err = exc.errors()[0]
    loc = [str(part) for part in err["loc"]]
    key = ".".join(loc) if loc else "<file>"
    line = _line_of(text, loc)
    where = f"{path}:{line}" if line else str(path)
    if err["type"] == "extra_forbidden":
        return f"{where}: unknown key '{key}'"
    value = _lookup(data, err["loc"])
    shown = f" = {value!r}" if value is not _MISSING else ""
    msg = err["msg"].removeprefix("Value error, ")
    return f"{where}: {key}{shown}: {msg}"


_MISSING = object()


def _lookup(data: Any, loc: tuple[Any, ...]) -> Any:
    for part in loc:
        try:
            data = data[part]
        except (KeyError, IndexError, TypeError):
            return _MISSING
    return data


def _line_of(text: str, loc: list[str]) -> int | None:
    """Line number of the deepest key of `loc` inside its [section], if it can be found."""
    keys = [k for k in loc if not k.isdigit()]
    if not keys:
        return None
    section, leaf = ".".join(keys[:-1]), keys[-1]
    current = ""
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        header = re.fullmatch(r"\[([^\[\]]+)\]", line)
        if header:
            current = header.group(1).strip()
            if not section and current == leaf:
                return number
            continue
        if re.match(rf"{re.escape(leaf)}\s*=", line) and current == section:
            return number
    return None
