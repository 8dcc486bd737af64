"""DAQ CAN messages: frame layout (ids, bits, byte order) plus the [daq] numbers of the config.

The layout says *where* a channel's raw count sits in a frame; scale, offset and the valid
raw range come from `[daq.<channel>]` of the config — the very numbers the `daq_map` block
uses — so the DBC, the C decoders and the model can never disagree. The decoder only
extracts raw integers; `daq_map` scales them (raw·scale + offset), which is exactly how
cantools scales a decoded signal.

A layout is the built-in default below, or a JSON file (format `sewt-can-layout/1`) that
`sewt dbc import` writes from a lab's DBC.

Besides the raw range of the config (what the field and the lab's DAQ can represent), a
signal may carry a physical plausibility range (`plausible_min`/`plausible_max`, in its
unit): the target checks every sample against both (`check_raw_range`), so that a channel
that saturates, sticks at full scale or carries garbage is a fault even when the full
16-bit range would accept it.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Literal

from sewt.codegen.blocks.daq_map import CHANNELS
from sewt.codegen.config import Config
from sewt.errors import UserError

LAYOUT_FORMAT = "sewt-can-layout/1"
ByteOrder = Literal["little_endian", "big_endian"]
CHANNEL_NAMES = [ch for ch, *_ in CHANNELS]
CHANNEL_UNITS = {ch: unit for ch, _, unit, _ in CHANNELS}
_C_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")

BUS_LOAD_WARN = 0.70
BUS_LOAD_ERROR = 1.00

# Physical plausibility of the default channels (docs/target.md, "DAQ plausibility"). Not a
# sensor rating — the lab's balance and accelerometers have their own, to put in a layout —
# but what a healthy tunnel wing can produce, with a margin, and below the int16 full scale
# of the default 0.005 /count (±163.8), so that the check can fire at all:
# - balance roll moment ±120 N·m: the stand-in wing (host/wing) peaks at 63 N·m with the
#   flaps stepping ±15° into the default 0.5 m/s gust, 87 N·m at twice that gust;
# - accelerations ±150 m/s² (≈ 15 g): 71 m/s² and 101 m/s² in the same two runs.
BALANCE_MX_PLAUSIBLE_NM = 120.0
ACC_PLAUSIBLE_M_S2 = 150.0


@dataclass(frozen=True)
class SignalLayout:
    """Where one DAQ channel's raw count sits in its frame (DBC conventions for start bit)."""

    channel: str
    start_bit: int
    length: int = 16
    byte_order: ByteOrder = "little_endian"
    signed: bool = True
    dbc_name: str = ""  # the name in the lab's DBC; empty: the channel name
    plausible_min: float | None = None  # physical plausibility, in the channel's unit
    plausible_max: float | None = None


@dataclass(frozen=True)
class MessageLayout:
    name: str
    frame_id: int
    dlc: int
    signals: list[SignalLayout]
    rate_hz: float = 3000.0
    timeout_ms: float = 5.0
    extended: bool = False


@dataclass(frozen=True)
class Layout:
    bitrate: int
    messages: list[MessageLayout]


def default_layout() -> Layout:
    """Two frames at 3 kHz: the balance alone (it is the load), the four accelerometers together."""
    return Layout(
        bitrate=1_000_000,
        messages=[
            MessageLayout("DAQ_BALANCE", 0x100, 2, [SignalLayout(
                "balance_mx", 0, plausible_min=-BALANCE_MX_PLAUSIBLE_NM,
                plausible_max=BALANCE_MX_PLAUSIBLE_NM)]),
            MessageLayout(
                "DAQ_ACC", 0x101, 8,
                [SignalLayout(f"acc{i}", 16 * (i - 1), plausible_min=-ACC_PLAUSIBLE_M_S2,
                              plausible_max=ACC_PLAUSIBLE_M_S2) for i in range(1, 5)],
            ),
        ],
    )


@dataclass(frozen=True)
class CanSignal:
    """A DAQ signal as the decoders, the DBC and the model see it."""

    name: str  # name in the DBC
    channel: str  # DAQ channel, model input `<channel>_raw`
    start_bit: int
    length: int
    byte_order: ByteOrder
    signed: bool
    scale: float
    offset: float
    unit: str
    raw_min: int
    raw_max: int
    plausible_min: float | None = None
    plausible_max: float | None = None

    @property
    def model_input(self) -> str:
        return f"{self.channel}_raw"

    def check_raw_range(self) -> tuple[int, int]:
        """The raw counts the target accepts: the raw range, narrowed to the counts whose
        physical value (raw · scale + offset) is plausible."""
        lo, hi = self.raw_min, self.raw_max
        bounds = [b for b in (self.plausible_min, self.plausible_max) if b is not None]
        if len(bounds) != 2:
            return lo, hi
        a, b = ((v - self.offset) / self.scale for v in bounds)
        return max(lo, math.ceil(min(a, b))), min(hi, math.floor(max(a, b)))

    @property
    def phys_min(self) -> float:
        return min(self.raw_min * self.scale + self.offset, self.raw_max * self.scale + self.offset)

    @property
    def phys_max(self) -> float:
        return max(self.raw_min * self.scale + self.offset, self.raw_max * self.scale + self.offset)

    def bit_range(self) -> tuple[int, int]:
        """The representable raw range of the field itself."""
        if self.signed:
            return -(1 << (self.length - 1)), (1 << (self.length - 1)) - 1
        return 0, (1 << self.length) - 1

    def bits(self) -> list[int]:
        """Positions the signal occupies, as little-endian bit indices of the 64-bit payload
        (byte b, bit k → 8b + k)."""
        if self.byte_order == "little_endian":
            return list(range(self.start_bit, self.start_bit + self.length))
        # Motorola: DBC start bit is the MSB; walk down within a byte, then to the next byte.
        out, pos = [], self.start_bit
        for _ in range(self.length):
            out.append(pos)
            pos = pos - 1 if pos % 8 else pos + 15
        return out

    def shift_in_u64(self) -> int:
        """Right shift of the LSB when the payload is read as one 64-bit word: little-endian
        word (byte 0 lowest) for Intel signals, big-endian word (byte 0 highest) for Motorola."""
        if self.byte_order == "little_endian":
            return self.start_bit
        msb = (7 - self.start_bit // 8) * 8 + self.start_bit % 8
        return msb - self.length + 1


@dataclass(frozen=True)
class CanMessage:
    name: str
    frame_id: int
    dlc: int
    signals: list[CanSignal]
    rate_hz: float
    timeout_ms: float
    extended: bool = False

    @property
    def c_name(self) -> str:
        return self.name.lower()


@dataclass(frozen=True)
class CanDaq:
    bitrate: int
    messages: list[CanMessage]
    source: str = "default"
    warnings: list[str] = field(default_factory=list)

    def signals(self) -> list[CanSignal]:
        return [s for m in self.messages for s in m.signals]


# ---------------------------------------------------------------------------------------
# Building from the config


def build_can_daq(cfg: Config) -> CanDaq:
    """The DAQ messages of `cfg`: layout from `[daq] can_layout`, numbers from `[daq.<ch>]`."""
    layout = load_layout(cfg.daq.can_layout)
    messages = []
    for m in layout.messages:
        sigs = []
        for s in m.signals:
            if s.channel not in CHANNEL_NAMES:
                raise UserError(
                    f"CAN layout {m.name}: signal for unknown DAQ channel '{s.channel}' "
                    f"(known: {', '.join(CHANNEL_NAMES)})"
                )
            c = getattr(cfg.daq, s.channel)
            sigs.append(CanSignal(
                name=s.dbc_name or s.channel, channel=s.channel, start_bit=s.start_bit,
                length=s.length, byte_order=s.byte_order, signed=s.signed, scale=c.scale,
                offset=c.offset, unit=CHANNEL_UNITS[s.channel], raw_min=c.raw_min,
                raw_max=c.raw_max, plausible_min=s.plausible_min, plausible_max=s.plausible_max,
            ))
        messages.append(CanMessage(
            m.name, m.frame_id, m.dlc, sigs, m.rate_hz, m.timeout_ms, m.extended
        ))
    daq = CanDaq(layout.bitrate, messages, cfg.daq.can_layout)
    daq.warnings.extend(validate_can_daq(daq, cfg.timing.ts_s))
    return daq


def validate_can_daq(daq: CanDaq, ts_s: float) -> list[str]:
    """Raise UserError on the first fault; return warnings (bus load over 70 %)."""
    seen_ids: dict[int, str] = {}
    seen_channels: dict[str, str] = {}
    for m in daq.messages:
        where = f"CAN message {m.name} (0x{m.frame_id:X})"
        if not _C_IDENT.match(m.name):
            raise UserError(f"{where}: name is not a C identifier")
        id_max = 0x1FFFFFFF if m.extended else 0x7FF
        if not 0 <= m.frame_id <= id_max:
            raise UserError(f"{where}: frame id outside 0..0x{id_max:X}")
        if m.frame_id in seen_ids:
            raise UserError(f"{where}: frame id also used by {seen_ids[m.frame_id]}")
        seen_ids[m.frame_id] = m.name
        if not 0 < m.dlc <= 8:
            raise UserError(f"{where}: DLC {m.dlc} outside 1..8 (classic CAN)")
        if not m.rate_hz > 0:
            raise UserError(f"{where}: rate_hz must be positive")
        if m.timeout_ms < 1e3 * ts_s:
            raise UserError(f"{where}: timeout {m.timeout_ms} ms is shorter than one step")
        used: dict[int, str] = {}
        for s in m.signals:
            sw = f"{where} signal {s.name}"
            if not _C_IDENT.match(s.name):
                raise UserError(f"{sw}: name is not a C identifier")
            if s.channel in seen_channels:
                raise UserError(f"{sw}: channel {s.channel} already carried by "
                                f"{seen_channels[s.channel]}")
            seen_channels[s.channel] = f"{m.name}.{s.name}"
            if not 1 <= s.length <= 32:
                raise UserError(f"{sw}: length {s.length} outside 1..32 bits")
            if not 0 <= s.start_bit < 64:
                raise UserError(f"{sw}: start bit {s.start_bit} outside 0..63")
            for b in s.bits():
                if not 0 <= b < 8 * m.dlc:
                    raise UserError(f"{sw}: bits {s.start_bit}+{s.length} ({s.byte_order}) "
                                    f"overflow the DLC of {m.dlc} bytes")
                if b in used:
                    raise UserError(f"{sw}: overlaps signal {used[b]} at bit {b}")
                used[b] = s.name
            lo, hi = s.bit_range()
            check_lo, check_hi = s.check_raw_range()
            if check_lo > check_hi:
                raise UserError(f"{sw}: plausible range {s.plausible_min}..{s.plausible_max} "
                                f"{s.unit} holds no count of the raw range {s.raw_min}.."
                                f"{s.raw_max} of [daq.{s.channel}]")
            if not lo <= s.raw_min < s.raw_max <= hi:
                raise UserError(
                    f"{sw}: raw range {s.raw_min}..{s.raw_max} of [daq.{s.channel}] does not fit "
                    f"a {'signed' if s.signed else 'unsigned'} {s.length}-bit field ({lo}..{hi})"
                )
    missing = [ch for ch in CHANNEL_NAMES if ch not in seen_channels]
    if missing:
        raise UserError(f"CAN layout {daq.source}: no message carries DAQ channel(s) "
                        f"{', '.join(missing)}")
    load = bus_load(daq)
    if load > BUS_LOAD_ERROR:
        raise UserError(f"CAN bus load {100 * load:.0f} % at {daq.bitrate} bit/s exceeds 100 % "
                        "(worst-case bit stuffing): raise the bitrate or lower the DAQ rate")
    if load > BUS_LOAD_WARN:
        return [f"CAN bus load {100 * load:.0f} % at {daq.bitrate} bit/s is over 70 % "
                "(worst-case bit stuffing)"]
    return []


def frame_bits(dlc: int, extended: bool = False) -> int:
    """Worst-case length of a classic CAN data frame in bits, stuffing included
    (Davis et al. 2007): 8n + 47 + ⌊(34 + 8n − 1)/4⌋ standard, 8n + 67 + ⌊(54 + 8n − 1)/4⌋
    extended; interframe space included."""
    if extended:
        return 8 * dlc + 67 + (54 + 8 * dlc - 1) // 4
    return 8 * dlc + 47 + (34 + 8 * dlc - 1) // 4


def bus_load(daq: CanDaq) -> float:
    bits_per_s = sum(m.rate_hz * frame_bits(m.dlc, m.extended) for m in daq.messages)
    return bits_per_s / daq.bitrate


def timeout_steps(m: CanMessage, ts_s: float) -> int:
    """Steps without a frame after which the message is stale."""
    return max(1, math.ceil(round(m.timeout_ms * 1e-3 / ts_s, 9)))


# ---------------------------------------------------------------------------------------
# Layout files


def load_layout(name: str) -> Layout:
    if name == "default":
        return default_layout()
    p = Path(name)
    if not p.is_file():
        raise UserError(f"{p}: CAN layout file not found ([daq] can_layout)")
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise UserError(f"{p}: not valid JSON: {exc}") from None
    return layout_from_dict(data, str(p))


def layout_from_dict(data: dict[str, Any], where: str) -> Layout:
    if data.get("format") != LAYOUT_FORMAT:
        raise UserError(f"{where}: format must be {LAYOUT_FORMAT!r}, got {data.get('format')!r}")
    try:
        messages = [
            MessageLayout(
                name=str(m["name"]), frame_id=int(m["frame_id"]), dlc=int(m["dlc"]),
                rate_hz=float(m.get("rate_hz", 3000.0)),
                timeout_ms=float(m.get("timeout_ms", 5.0)),
                extended=bool(m.get("extended", False)),
                signals=[
                    SignalLayout(
                        channel=str(s["channel"]), start_bit=int(s["start_bit"]),
                        length=int(s["length"]), byte_order=_byte_order(s["byte_order"], where),
                        signed=bool(s["signed"]), dbc_name=str(s.get("dbc_name", "")),
                        plausible_min=_optional_float(s.get("plausible_min")),
                        plausible_max=_optional_float(s.get("plausible_max")),
                    )
                    for s in m["signals"]
                ],
            )
            for m in data["messages"]
        ]
        return Layout(int(data["bitrate"]), messages)
    except (KeyError, TypeError, ValueError) as exc:
        raise UserError(f"{where}: bad CAN layout entry: {exc!r}") from None


def _optional_float(value: Any) -> float | None:
    return None if value is None else float(value)


def _byte_order(value: Any, where: str) -> ByteOrder:
    if value == "little_endian":
        return "little_endian"
    if value == "big_endian":
        return "big_endian"
    raise UserError(f"{where}: byte_order must be little_endian or big_endian, got {value!r}")


def layout_to_dict(layout: Layout) -> dict[str, Any]:
    return {"format": LAYOUT_FORMAT, **asdict(layout)}
