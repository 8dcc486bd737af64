"""One typed, validated configuration for every block, with the paper's values as defaults.

Degrees appear only here and at the CLI (the keys say `_deg`); everything handed to the
blocks is SI. A bad file gets one line naming file, line, key, value and what is allowed.
"""

from __future__ import annotations

import difflib
import math
import re
import tomllib
import typing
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
        3.0, ge=0.001, le=10,
        description="the stick authority fades in over this time after engagement (smoothstep)",
    )
    gla_fade_s: float = Field(
        4.0, ge=0.001, le=10,
        description="the GLA acceleration feedback fades in over this time (4 s: slower "
                    "than the resonant GLA's own envelope, so switching on does not "
                    "overshoot it)",
    )
    gla_fade_out_s: float = Field(
        1.0, ge=0.001, le=10,
        description="the GLA acceleration feedback fades out over this time when GLA is "
                    "switched off while engaged (an operator switching it off wants it "
                    "off soon; disarming is immediate either way)",
    )


class ErrorController(_Section):
    """PID through one common integrator (Fig. 9). The gains default to the ones the design
    file was tuned with (metadata loop_tuning.error_controller: the outer loop is part of
    the design, docs/synthesis.md), else poles at (s+1)^3."""

    k_rate_1_s: float | None = Field(
        None, ge=0, le=1e3, description="rate error gain (D on angle); default: the design's")
    k_angle_1_s2: float | None = Field(
        None, ge=0, le=1e4, description="angle error gain; default: the design's")
    k_int_1_s3: float | None = Field(
        None, ge=0, le=1e5, description="integral of angle error gain; default: the design's")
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
        "structured",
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
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise UserError(f"{p}: not UTF-8 text (byte {exc.start}): a config is a TOML file"
                        ) from None
    except OSError as exc:
        raise UserError(f"{p}: cannot read the config: {exc.strerror}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"{p}: not valid TOML: {exc}") from None
    _no_booleans(p, text, data, Config, [])
    try:
        cfg = Config.model_validate(data)
    except ValidationError as exc:
        raise UserError(_describe(p, text, data, exc)) from None
    _check_blocks(p, text, data, cfg)
    return cfg.model_copy(update={"source": str(p)})


def _where(path: Path, text: str, loc: list[str]) -> str:
    line = _line_of(text, loc)
    return f"{path}:{line}" if line else str(path)


def _accepts_bool(annotation: Any) -> bool:
    return annotation is bool or bool in typing.get_args(annotation)


def _no_booleans(path: Path, text: str, data: Any, model: type[BaseModel],
                 loc: list[str]) -> None:
    """pydantic takes `true` as 1.0 for a float: a boolean is not a number (issue 14)."""
    if not isinstance(data, dict):
        return
    for key, value in data.items():
        field = model.model_fields.get(key)
        if field is None:
            continue  # pydantic reports the unknown key
        ann, here = field.annotation, [*loc, key]
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            _no_booleans(path, text, value, ann, here)
            continue
        items = list(enumerate(value)) if isinstance(value, list) else [(None, value)]
        for i, item in items:
            if isinstance(item, bool) and not _accepts_bool(ann):
                name = ".".join(here) + ("" if i is None else f"[{i}]")
                raise UserError(f"{_where(path, text, here)}: {name} = {str(item).lower()}: "
                                f"a boolean is not a number (expected {_expected(here)})")


def _field(loc: list[str]) -> tuple[type[BaseModel], Any] | None:
    """The section model and field (FieldInfo) at `loc` (list indices skipped)."""
    model: type[BaseModel] = Config
    field = None
    for part in [k for k in loc if not k.isdigit()]:
        if field is not None:
            ann = field.annotation
            if not (isinstance(ann, type) and issubclass(ann, BaseModel)):
                return None
            model = ann
        field = model.model_fields.get(part)
        if field is None:
            return None
    return (model, field) if field is not None else None


def _block_bounds() -> dict[str, tuple[float, float, str]]:
    """Config key → (lo, hi) in the key's own unit, and where the bound comes from: the
    blocks' parameter bounds, for the default configuration."""
    from sewt.codegen.blocks import config_params

    out = {}
    for block, prm in config_params(Config()):
        if prm.key:
            lo, hi = sorted((prm.lo / prm.per_key, prm.hi / prm.per_key))
            out[prm.key] = (lo, hi, f"{block}.{prm.name} in [{prm.lo:g}, {prm.hi:g}] {prm.unit}")
    return out


def _fmt(x: float, upper: bool) -> str:
    """Shortest text of a bound that stays inside it once read back (85.943669, not 85.94)."""
    for digits in range(6, 18):
        s = f"{x:.{digits}g}"
        if (float(s) <= x) if upper else (float(s) >= x):
            return s
    return repr(x)


def _range(loc: list[str], block: tuple[float, float] | None = None) -> str:
    """The whole allowed range of a numeric key: its own bounds and its block's, together."""
    lo, lo_open, hi, hi_open = -math.inf, False, math.inf, False
    found = _field(loc)
    metadata = list(found[1].metadata) if found is not None else []
    if found is not None and loc[-1].isdigit():  # a list item: list[Annotated[float, ...]]
        for arg in typing.get_args(found[1].annotation):
            for info in typing.get_args(arg)[1:]:
                metadata += getattr(info, "metadata", [])
    if found is not None:
        for m in metadata:
            for attr, is_lo, is_open in (("gt", True, True), ("ge", True, False),
                                         ("lt", False, True), ("le", False, False)):
                v = getattr(m, attr, None)
                if v is None:
                    continue
                if is_lo and (v > lo or (v == lo and is_open)):
                    lo, lo_open = float(v), is_open
                if not is_lo and (v < hi or (v == hi and is_open)):
                    hi, hi_open = float(v), is_open
    if block is None:
        try:
            bounds = _block_bounds().get(".".join(loc))
        except Exception:  # the bound table is a courtesy for the message only
            bounds = None
        block = bounds[:2] if bounds else None
    if block is not None:
        if block[0] > lo:
            lo, lo_open = block[0], False
        if block[1] < hi:
            hi, hi_open = block[1], False
    low = f"{_fmt(lo, upper=False)} {'<' if lo_open else '<='} " if lo > -math.inf else ""
    high = f" {'<' if hi_open else '<='} {_fmt(hi, upper=True)}" if hi < math.inf else ""
    return f"{low}value{high}" if low or high else "any finite number"


def _expected(loc: list[str]) -> str:
    found = _field(loc)
    if found is None:
        return "a number"
    ann = found[1].annotation
    if ann is int or (typing.get_origin(ann) is list and typing.get_args(ann)[:1] == (int,)):
        kind = "an integer"
    elif ann is str:
        return "a string"
    else:
        kind = "a number"
    allowed = _range(loc)
    return kind if allowed == "any finite number" else f"{kind}, {allowed}"


class BlockBoundError(UserError, ValueError):
    """A configuration value that pydantic took but its block refuses (`check_blocks`). The
    message names the key, the value and the whole allowed range, without a file: each
    entry point puts its own place in front (`load_config` the TOML file and line, a
    campaign spec its own line and case). `loc` is the key's path ([] if the parameter
    has no configuration key). A ValueError too, as the ParamRangeError it replaces."""

    def __init__(self, message: str, loc: list[str]) -> None:
        super().__init__(message)
        self.loc = loc


def check_blocks(cfg: Config, data: dict[str, Any] | None = None) -> None:
    """Each value inside its block's parameter bounds: the bound is the block's (codegen/
    blocks/*.py), not a copy, so a value the config took cannot fail the generator later
    (chain.build_definitions would raise ParamRangeError, a traceback). `Config()` and
    `Config.model_validate` do not run this check (it imports every block, and CasADi):
    whoever validates a configuration from user input calls it, as `load_config` does.
    `data`: the input as given (the value is quoted as the user wrote it)."""
    from sewt.codegen.block import ParamRangeError
    from sewt.codegen.blocks import config_params

    try:
        config_params(cfg)
    except ParamRangeError as exc:
        prm = exc.param
        source = f"{exc.block} block: {prm.name} in [{prm.lo:g}, {prm.hi:g}] {prm.unit}"
        if not prm.key:
            raise BlockBoundError(f"{source}, got {prm.value!r}", []) from None
        loc = prm.key.split(".")
        where = tuple(int(k) if k.isdigit() else k for k in loc)
        value = _lookup(data, where) if data is not None else _MISSING
        value = _lookup(cfg.model_dump(), where) if value is _MISSING else value
        lo, hi = sorted((prm.lo / prm.per_key, prm.hi / prm.per_key))
        name = loc[0] + "".join(f"[{k}]" if k.isdigit() else f".{k}" for k in loc[1:])
        raise BlockBoundError(f"{name} = {value!r}: outside the allowed range "
                              f"{_range(loc, (lo, hi))} ({source})", loc) from None


def _check_blocks(path: Path, text: str, data: dict[str, Any], cfg: Config) -> None:
    try:
        check_blocks(cfg, data)
    except BlockBoundError as exc:
        where = _where(path, text, exc.loc) if exc.loc else str(path)
        raise UserError(f"{where}: {exc}") from None


RANGE_ERRORS = {"greater_than", "greater_than_equal", "less_than", "less_than_equal",
                "finite_number"}


def _describe(path: Path, text: str, data: dict[str, Any], exc: ValidationError) -> str:
    err = exc.errors()[0]
    loc = [str(part) for part in err["loc"]]
    key = ".".join(loc) if loc else "<file>"
    where = _where(path, text, loc)
    if err["type"] == "extra_forbidden":
        return f"{where}: unknown key '{key}'{_allowed_keys(loc)}"
    value = _lookup(data, err["loc"])
    shown = f" = {value!r}" if value is not _MISSING else ""
    msg = err["msg"].removeprefix("Value error, ")
    if err["type"] in RANGE_ERRORS:
        msg = f"outside the allowed range {_range(loc)}"
    elif err["type"].endswith(("_type", "_parsing")) and _field(loc) is not None:
        msg = f"{msg} (expected {_expected(loc)})"
    return f"{where}: {key}{shown}: {msg}"


def _allowed_keys(loc: list[str]) -> str:
    """': did you mean ...? (allowed in [section]: ...)' for an unknown key."""
    section = loc[:-1]
    found = _field(section) if section else None
    if section and found is None:
        return ""
    model = Config if not section else found[1].annotation
    if not (isinstance(model, type) and issubclass(model, BaseModel)):
        return ""
    allowed = [k for k, f in model.model_fields.items() if not f.exclude]
    close = difflib.get_close_matches(loc[-1], allowed, n=3, cutoff=0.6)
    hint = f": did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
    where = f"[{'.'.join(section)}]" if section else "sections"
    return f"{hint} (allowed {where}: {', '.join(allowed)})"


_MISSING = object()


def _lookup(data: Any, loc: tuple[Any, ...]) -> Any:
    for part in loc:
        try:
            data = data[part]
        except (KeyError, IndexError, TypeError):
            return _MISSING
    return data


def _keys(text: str) -> list[str]:
    return [k.strip().strip("\"'") for k in text.split(".")]


def _line_of(text: str, loc: list[str]) -> int | None:
    """Line number of `loc` in the TOML text: its `key =` line under its [table] header,
    a dotted key, the line of an inline table that holds it, or the table's header."""
    want = [k for k in loc if not k.isdigit()]
    if not want:
        return None
    header: list[str] = []
    fallback = None
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        m = re.fullmatch(r"\[([^\[\]]+)\]", line)
        if m:
            header = _keys(m.group(1))
            if header == want and fallback is None:
                fallback = number
            continue
        m = re.match(r"([A-Za-z0-9_\-.\"' ]+?)\s*=", line)
        if not m:
            continue
        path = header + _keys(m.group(1))
        if path == want:
            return number
        n = len(path)
        if n < len(want) and path == want[:n]:
            rest = line[m.end():]
            if all(re.search(rf"(^|[{{,\s.]){re.escape(k)}\s*=", rest) for k in want[n:]):
                return number
    return fallback
