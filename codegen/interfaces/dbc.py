"""DBC through cantools: export the DAQ messages, import a lab's DBC onto the DAQ channels.

Export writes each DAQ signal with the config's scale and offset and, as its physical
min/max, the image of `[daq.<channel>] raw_min..raw_max`. Each message carries the
standard GenMsgCycleTime (whole milliseconds, at least 1: it cannot say 3 kHz, which is
1 ms there), the exact rate and the timeout as attributes `SewtRateHz` / `SewtTimeoutMs`
(with their BA_DEF_), and both in the comment too (`rate_hz=3000 timeout_ms=5`). A
physical plausibility range goes into the signal comment (`plausible=-120.0..120.0`) and
comes back on import.

Import matches signals to DAQ channels by name (case-insensitive, `_raw` suffix allowed,
or an explicit `channel=SIGNAL` map) and returns the layout JSON plus the `[daq]` TOML
that, together, reproduce the lab's frames.
"""

from __future__ import annotations

import math
import re
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cantools
from cantools.database import Database, Message, Node, Signal
from cantools.database.can.formats.dbc import (
    DbcAttribute,
    DbcAttributeDefinition,
    DbcSpecifics,
)
from cantools.database.conversion import BaseConversion

from sewt.codegen.interfaces.can_daq import (
    CHANNEL_NAMES,
    CHANNEL_UNITS,
    LAYOUT_FORMAT,
    CanDaq,
    Layout,
    MessageLayout,
    SignalLayout,
    layout_to_dict,
)
from sewt.codegen.interfaces.dbc_units import factor as unit_factor
from sewt.errors import UserError

_RATE = re.compile(r"rate_hz=([0-9.eE+-]+)")
_TIMEOUT = re.compile(r"timeout_ms=([0-9.eE+-]+)")
_PLAUSIBLE = re.compile(r"plausible=([0-9.eE+-]+)\.\.([0-9.eE+-]+)")
# Message attributes beside the standard GenMsgCycleTime (whole ms: it cannot say 3 kHz):
# the exact rate and the DAQ timeout the target enforces.
RATE_ATTR = "SewtRateHz"
TIMEOUT_ATTR = "SewtTimeoutMs"
CYCLE_ATTR = "GenMsgCycleTime"
_DEFS = {
    CYCLE_ATTR: DbcAttributeDefinition(CYCLE_ATTR, default_value=0, kind="BO_",
                                       type_name="INT", minimum=0, maximum=65535),
    RATE_ATTR: DbcAttributeDefinition(RATE_ATTR, default_value=0.0, kind="BO_",
                                      type_name="FLOAT", minimum=0.0, maximum=1.0e6),
    TIMEOUT_ATTR: DbcAttributeDefinition(TIMEOUT_ATTR, default_value=0.0, kind="BO_",
                                         type_name="FLOAT", minimum=0.0, maximum=1.0e9),
}


def cycle_time_ms(rate_hz: float) -> int:
    """GenMsgCycleTime: the period in whole ms, at least 1 (the finest a DBC can say;
    SewtRateHz carries the exact rate)."""
    return max(1, round(1000.0 / rate_hz))


def _signal_comment(s: Any) -> str:
    text = f"DAQ channel {s.channel}; model input {s.model_input}"
    if s.plausible_min is not None and s.plausible_max is not None:
        text += f"; plausible={float(s.plausible_min)!r}..{float(s.plausible_max)!r}"
    return text


def _plausible(sig: Signal) -> tuple[float | None, float | None]:
    m = _PLAUSIBLE.search(sig.comment or "")
    return (float(m.group(1)), float(m.group(2))) if m else (None, None)


def to_cantools(daq: CanDaq) -> Database:
    messages = []
    for m in daq.messages:
        signals = [
            Signal(
                name=s.name, start=s.start_bit, length=s.length, byte_order=s.byte_order,
                is_signed=s.signed,
                conversion=BaseConversion.factory(scale=s.scale, offset=s.offset),
                minimum=s.phys_min, maximum=s.phys_max, unit=s.unit,
                comment=_signal_comment(s),
                receivers=["TARGET"],
            )
            for s in m.signals
        ]
        attrs = OrderedDict([
            (RATE_ATTR, DbcAttribute(float(m.rate_hz), _DEFS[RATE_ATTR])),
            (TIMEOUT_ATTR, DbcAttribute(float(m.timeout_ms), _DEFS[TIMEOUT_ATTR])),
        ])
        messages.append(Message(
            frame_id=m.frame_id, name=m.name, length=m.dlc, signals=signals,
            is_extended_frame=m.extended, senders=["DAQ"],
            comment=f"rate_hz={m.rate_hz:g} timeout_ms={m.timeout_ms:g}",
            cycle_time=cycle_time_ms(m.rate_hz), dbc_specifics=DbcSpecifics(attributes=attrs),
        ))
    nodes = [Node("DAQ", comment="tunnel data acquisition"),
             Node("TARGET", comment="sewt-target, the 1 kHz real-time target")]
    return Database(messages=messages, nodes=nodes,
                    dbc_specifics=DbcSpecifics(attribute_definitions=OrderedDict(_DEFS)))


def export_dbc(daq: CanDaq, path: Path) -> None:
    try:
        path.write_text(to_cantools(daq).as_dbc_string(), encoding="utf-8")
    except OSError as exc:
        raise UserError(f"{path}: cannot write DBC: {exc.strerror}") from None


DEFAULT_RATE_HZ = 3000.0  # the paper's DAQ rate: what a message without a cycle time gets
MAX_SIGNAL_BITS = 32  # the C decoders' widest field


@dataclass
class DbcImport:
    """What `import_dbc` found: the layout, the `[daq]` TOML, and what it assumed or
    converted (one line each, for the operator to read)."""

    layout: dict[str, Any]
    toml: str
    notes: list[str] = field(default_factory=list)
    assumed_rates: list[str] = field(default_factory=list)  # messages at DEFAULT_RATE_HZ


def import_dbc(
    path: Path, mapping: dict[str, str] | None = None, bitrate: int = 1_000_000
) -> tuple[dict[str, Any], str]:
    """Return (layout JSON dict, `[daq]` TOML text) for the DAQ channels found in `path`."""
    got = read_lab_dbc(path, mapping, bitrate)
    return got.layout, got.toml


def _text(path: Path) -> str:
    """The DBC's text: UTF-8 where it is valid UTF-8 (what current tools write: `m/s²`,
    `°C`), else cp1252 (the DBC's traditional code page, cantools' default); newlines as
    a text-mode read gives them."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise UserError(f"{path}: DBC file not found") from None
    except OSError as exc:
        raise UserError(f"{path}: cannot read DBC: {exc.strerror}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        text = data.decode("cp1252", errors="replace")
    return text.replace("\r\n", "\n").replace("\r", "\n")  # as a text-mode read


def _one_line(exc: Exception) -> str:
    return " ".join(str(exc).split())


def _load(path: Path) -> tuple[Database, str]:
    """The DBC, and what cantools' strict reading refuses in it ("" if nothing). A fault
    only strict reading finds (overlapping signals, a signal past its message's end)
    counts only in a message that carries a DAQ channel (`_check_strict`): a lab's DBC is
    not refused for a flaw in a message the DAQ does not use. (What cantools refuses even
    then — a VAL_ of no signal, an id too wide — refuses the file.)"""
    text = _text(path)
    try:
        db = cantools.database.load_string(text, database_format="dbc", strict=True)
        fault = ""
    except Exception as exc:  # cantools raises many types for a bad file
        fault = _one_line(exc)
        try:
            db = cantools.database.load_string(text, database_format="dbc", strict=False)
        except Exception as exc2:
            raise UserError(f"{path}: cannot read DBC: {_one_line(exc2)}") from None
    if not isinstance(db, Database):
        raise UserError(f"{path}: not a CAN database")
    return db, fault


def _check_strict(path: Path, ch: str, msg: Message) -> None:
    """cantools' strict checks of one message (its signals overlap or overflow)."""
    try:
        Message(frame_id=msg.frame_id, name=msg.name, length=msg.length,
                signals=msg.signals, is_extended_frame=msg.is_extended_frame, strict=True)
    except Exception as exc:
        raise UserError(f"{path}: message {msg.name} (DAQ channel {ch}): "
                        f"{_one_line(exc)}") from None


def read_lab_dbc(
    path: Path,
    mapping: dict[str, str] | None = None,
    bitrate: int = 1_000_000,
    rates: dict[str, float] | None = None,
    assume_units: dict[str, str] | None = None,
) -> DbcImport:
    """Map a lab's DBC onto the DAQ channels.

    `mapping`: channel -> SIGNAL or MESSAGE.SIGNAL; `rates`: message -> Hz for messages
    (without a cycle time, or to override it); `assume_units`: channel -> the unit its
    DBC signal is in, where the DBC's own unit is missing or unknown."""
    if not bitrate > 0:
        raise UserError(f"--bitrate {bitrate}: must be a positive number of bit/s")
    db, fault = _load(path)
    mapping, rates, assume_units = dict(mapping or {}), dict(rates or {}), dict(assume_units or {})
    for what, keys in (("--map", mapping), ("--assume-unit", assume_units)):
        for ch in keys:
            if ch not in CHANNEL_NAMES:
                known = ", ".join(CHANNEL_NAMES)
                raise UserError(f"{what} {ch}=...: unknown DAQ channel (known: {known})")
    names = {m.name for m in db.messages}
    for name, hz in rates.items():
        if name not in names:
            raise UserError(f"--rate {name}={hz:g}: no message {name} in {path}")
    found = _find_channels(path, db, mapping)
    notes: list[str] = []
    if fault:
        notes.append(f"{path.name}: {fault} (cantools' strict reading): not in a message that "
                     "carries a DAQ channel, so not in the way")
    assumed: list[str] = []
    messages: dict[str, MessageLayout] = {}
    toml = ["[daq]", "can_layout = \"LAYOUT_PATH\"", ""]
    for ch in CHANNEL_NAMES:
        msg, sig = found[ch]
        where = f"{path}: {msg.name}.{sig.name} (DAQ channel {ch})"
        _check_signal(where, sig)
        k = _unit_factor(where, ch, sig, assume_units, notes)
        if sig.choices:
            notes.append(f"{ch}: {sig.name} has named values ({_choices(sig)}): decoded "
                         "as numbers, the names are not checked")
        if msg.name not in messages:
            _check_message(path, ch, msg)
            if fault:
                _check_strict(path, ch, msg)
            rate, timeout = _rate_timeout(path, msg, rates, notes)
            if msg.name not in rates and not _has_rate(msg):
                assumed.append(msg.name)
            messages[msg.name] = MessageLayout(msg.name, msg.frame_id, msg.length, [], rate,
                                               timeout, msg.is_extended_frame)
        lo, hi = _plausible(sig)
        messages[msg.name].signals.append(SignalLayout(
            ch, sig.start, sig.length, sig.byte_order, sig.is_signed, sig.name,
            None if lo is None else k * lo, None if hi is None else k * hi,
        ))
        raw_min, raw_max = _raw_range(sig)
        toml += [f"[daq.{ch}]", f"scale = {k * float(sig.scale)!r}",
                 f"offset = {k * float(sig.offset)!r}",
                 f"raw_min = {raw_min}", f"raw_max = {raw_max}", ""]
    for name, hz in rates.items():
        if name not in messages:
            notes.append(f"--rate {name}={hz:g}: {name} carries no DAQ channel; not used")
    layout = Layout(bitrate, list(messages.values()))
    return DbcImport(layout_to_dict(layout), "\n".join(toml), notes, assumed)


def _find_channels(path: Path, db: Database, mapping: dict[str, str]
                   ) -> dict[str, tuple[Message, Signal]]:
    """Each DAQ channel's (message, signal): by --map (SIGNAL or MESSAGE.SIGNAL), else by
    name; a name in several messages must be chosen as MESSAGE.SIGNAL."""
    found: dict[str, tuple[Message, Signal]] = {}
    for ch, want in mapping.items():
        hits = [(m, s) for m in db.messages for s in m.signals
                if want in (s.name, f"{m.name}.{s.name}")]
        if not hits:
            raise UserError(f"--map {ch}={want}: no signal {want} in {path}")
        if len(hits) > 1:
            choices = " or ".join(f"{m.name}.{s.name}" for m, s in hits)
            raise UserError(f"--map {ch}={want}: {want} is in {len(hits)} messages of {path}; "
                            f"choose one: --map {ch}={choices}")
        found[ch] = hits[0]
    claimed = {(m.name, s.name) for m, s in found.values()}
    for msg in db.messages:
        for sig in msg.signals:
            ch = sig.name.lower().removesuffix("_raw")
            if ch not in CHANNEL_NAMES or ch in mapping or (msg.name, sig.name) in claimed:
                continue
            if ch in found:
                first = f"{found[ch][0].name}.{found[ch][1].name}"
                raise UserError(f"{path}: DAQ channel {ch} matches both {first} "
                                f"and {msg.name}.{sig.name}: choose one with "
                                f"--map {ch}=MESSAGE.SIGNAL")
            found[ch] = (msg, sig)
    missing = [ch for ch in CHANNEL_NAMES if ch not in found]
    if missing:
        raise UserError(f"{path}: no signal for DAQ channel(s) {', '.join(missing)} "
                        "(match by name, or pass --map CHANNEL=SIGNAL)")
    return found


def _check_message(path: Path, ch: str, msg: Message) -> None:
    where = f"{path}: message {msg.name} (DAQ channel {ch})"
    if msg.is_fd:
        raise UserError(f"{where} is a CAN FD frame (VFrameFormat); the target's DAQ "
                        "receives classic CAN frames only")
    if not 0 < msg.length <= 8:
        raise UserError(f"{where} has {msg.length} data bytes; classic CAN carries 1..8")


def _check_signal(where: str, sig: Signal) -> None:
    if sig.is_float:
        raise UserError(f"{where} is a float signal; DAQ channels are integer counts")
    if sig.is_multiplexer or sig.multiplexer_ids:
        raise UserError(f"{where} is multiplexed; not supported")
    if sig.length > MAX_SIGNAL_BITS:
        raise UserError(f"{where} is a {sig.length}-bit signal; DAQ channels are at most "
                        f"{MAX_SIGNAL_BITS} bits")
    if not (math.isfinite(sig.scale) and sig.scale != 0):
        raise UserError(f"{where}: scale {sig.scale!r}: must be finite and non-zero "
                        "(every raw value would read as the offset)")
    if not math.isfinite(sig.offset):
        raise UserError(f"{where}: offset {sig.offset!r}: must be finite")


def _choices(sig: Signal, shown: int = 3) -> str:
    """`VAL_ 0 "Signal ok", 1 "Line error", ...`: the first few named values."""
    items = [f'{int(v)} "{name}"' for v, name in list(sig.choices.items())[:shown]]
    more = ", ..." if len(sig.choices) > shown else ""
    return f"VAL_ {', '.join(items)}{more}"


def _has_rate(msg: Message) -> bool:
    """Whether the DBC says a rate for `msg` (sewt comment/attribute or a cycle time)."""
    attrs = msg.dbc.attributes if msg.dbc is not None else {}
    return bool(_RATE.search(msg.comment or "") or RATE_ATTR in attrs or msg.cycle_time)


def _unit_factor(where: str, ch: str, sig: Signal, assume: dict[str, str],
                 notes: list[str]) -> float:
    """The factor from the signal's unit to the channel's (stated in `notes` unless 1)."""
    channel_unit = CHANNEL_UNITS[ch]
    unit = assume.get(ch, sig.unit or "")
    k = unit_factor(unit, channel_unit, where)
    said = f" (--assume-unit; the DBC says '{sig.unit or ''}')" if ch in assume else ""
    if k != 1.0:
        notes.append(f"{ch}: {sig.name} in {unit}{said} converted to {channel_unit}: "
                     f"scale and offset x {k!r}")
    elif said:
        notes.append(f"{ch}: {sig.name} taken as {unit}{said}")
    return k


def _positive_rate(value: float, what: str) -> float:
    if not (math.isfinite(value) and value > 0):
        raise UserError(f"{what}: rate {value:g} Hz: must be a positive number of Hz")
    return value


def _rate_timeout(path: Path, msg: Message, rates: dict[str, float],
                  notes: list[str]) -> tuple[float, float]:
    """Rate: --rate, else the sewt comment/attribute, else GenMsgCycleTime, else 3000 Hz
    (stated). Timeout: the sewt comment/attribute, else 5 periods (at least 5 ms)."""
    comment = msg.comment or ""
    attrs = msg.dbc.attributes if msg.dbc is not None else {}
    where = f"{path}: message {msg.name}"
    rate = _RATE.search(comment)
    if msg.name in rates:
        rate_hz = _positive_rate(rates[msg.name], f"--rate {msg.name}")
    elif rate:
        rate_hz = _positive_rate(_number(rate.group(1), where), where)
    elif RATE_ATTR in attrs:
        rate_hz = _positive_rate(float(attrs[RATE_ATTR].value), f"{where} {RATE_ATTR}")
    elif msg.cycle_time:
        rate_hz = _positive_rate(1000.0 / msg.cycle_time, f"{where} GenMsgCycleTime")
        if CYCLE_ATTR not in attrs:  # the BA_DEF_DEF_ of the whole DBC, not the message's
            notes.append(f"{msg.name}: {rate_hz:g} Hz from the DBC's default GenMsgCycleTime "
                         f"{msg.cycle_time} ms (--rate {msg.name}=HZ sets it)")
    else:
        rate_hz = DEFAULT_RATE_HZ
        notes.append(f"{msg.name}: no cycle time in the DBC: {rate_hz:g} Hz assumed "
                     f"(--rate {msg.name}=HZ sets it)")
    timeout = _TIMEOUT.search(comment)
    if timeout:
        timeout_ms = _number(timeout.group(1), where)
    elif TIMEOUT_ATTR in attrs:
        timeout_ms = float(attrs[TIMEOUT_ATTR].value)
    else:
        timeout_ms = max(5.0, 5 * 1000.0 / rate_hz)
    if not (math.isfinite(timeout_ms) and timeout_ms > 0):
        raise UserError(f"{where}: timeout {timeout_ms:g} ms: must be positive")
    return rate_hz, timeout_ms


def _number(text: str, where: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise UserError(f"{where}: '{text}' is not a number") from None


def _raw_range(sig: Signal) -> tuple[int, int]:
    """The raw range the DBC's physical min/max allow, inside the field's own range."""
    lo = -(1 << (sig.length - 1)) if sig.is_signed else 0
    hi = (1 << (sig.length - 1)) - 1 if sig.is_signed else (1 << sig.length) - 1
    if sig.minimum is None or sig.maximum is None or sig.minimum >= sig.maximum:
        return lo, hi
    a = (sig.minimum - sig.offset) / sig.scale
    b = (sig.maximum - sig.offset) / sig.scale
    rmin, rmax = math.ceil(min(a, b) - 1e-9), math.floor(max(a, b) + 1e-9)
    return max(lo, rmin), min(hi, rmax)


__all__ = ["LAYOUT_FORMAT", "DbcImport", "export_dbc", "import_dbc", "read_lab_dbc",
           "to_cantools"]
