"""DBC through cantools: export the DAQ messages, import a lab's DBC onto the DAQ channels.

Export writes each DAQ signal with the config's scale and offset and, as its physical
min/max, the image of `[daq.<channel>] raw_min..raw_max`. Rate and timeout go into the
message comment (`rate_hz=3000 timeout_ms=5`): DBC's GenMsgCycleTime is whole
milliseconds and cannot say 3 kHz. A physical plausibility range goes into the signal
comment (`plausible=-120.0..120.0`) and comes back on import.

Import matches signals to DAQ channels by name (case-insensitive, `_raw` suffix allowed,
or an explicit `channel=SIGNAL` map) and returns the layout JSON plus the `[daq]` TOML
that, together, reproduce the lab's frames.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import cantools
from cantools.database import Database, Message, Node, Signal
from cantools.database.conversion import BaseConversion

from sewt.codegen.interfaces.can_daq import (
    CHANNEL_NAMES,
    LAYOUT_FORMAT,
    CanDaq,
    Layout,
    MessageLayout,
    SignalLayout,
    layout_to_dict,
)
from sewt.errors import UserError

_RATE = re.compile(r"rate_hz=([0-9.eE+-]+)")
_TIMEOUT = re.compile(r"timeout_ms=([0-9.eE+-]+)")
_PLAUSIBLE = re.compile(r"plausible=([0-9.eE+-]+)\.\.([0-9.eE+-]+)")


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
        messages.append(Message(
            frame_id=m.frame_id, name=m.name, length=m.dlc, signals=signals,
            is_extended_frame=m.extended, senders=["DAQ"],
            comment=f"rate_hz={m.rate_hz:g} timeout_ms={m.timeout_ms:g}",
        ))
    nodes = [Node("DAQ", comment="tunnel data acquisition"),
             Node("TARGET", comment="sewt-target, the 1 kHz real-time target")]
    return Database(messages=messages, nodes=nodes)


def export_dbc(daq: CanDaq, path: Path) -> None:
    try:
        path.write_text(to_cantools(daq).as_dbc_string(), encoding="utf-8")
    except OSError as exc:
        raise UserError(f"{path}: cannot write DBC: {exc.strerror}") from None


def import_dbc(
    path: Path, mapping: dict[str, str] | None = None, bitrate: int = 1_000_000
) -> tuple[dict[str, Any], str]:
    """Return (layout JSON dict, `[daq]` TOML text) for the DAQ channels found in `path`."""
    try:
        db = cantools.database.load_file(str(path), database_format="dbc", strict=True)
    except FileNotFoundError:
        raise UserError(f"{path}: DBC file not found") from None
    except Exception as exc:  # cantools raises many types for a bad file
        raise UserError(f"{path}: cannot read DBC: {exc}") from None
    if not isinstance(db, Database):
        raise UserError(f"{path}: not a CAN database")
    mapping = dict(mapping or {})
    for ch in mapping:
        if ch not in CHANNEL_NAMES:
            known = ", ".join(CHANNEL_NAMES)
            raise UserError(f"--map {ch}=...: unknown DAQ channel (known: {known})")
    found: dict[str, tuple[Message, Signal]] = {}
    for msg in db.messages:
        for sig in msg.signals:
            matched = _channel_of(sig.name, mapping)
            if matched is None:
                continue
            ch = matched
            if ch in found:
                first = f"{found[ch][0].name}.{found[ch][1].name}"
                raise UserError(f"{path}: DAQ channel {ch} matches both {first} "
                                f"and {msg.name}.{sig.name}")
            found[ch] = (msg, sig)
    missing = [ch for ch in CHANNEL_NAMES if ch not in found]
    if missing:
        raise UserError(f"{path}: no signal for DAQ channel(s) {', '.join(missing)} "
                        "(match by name, or pass --map CHANNEL=SIGNAL)")
    messages: dict[str, MessageLayout] = {}
    toml = ["[daq]", "can_layout = \"LAYOUT_PATH\"", ""]
    for ch in CHANNEL_NAMES:
        msg, sig = found[ch]
        if sig.is_float:
            raise UserError(f"{path}: {msg.name}.{sig.name} is a float signal; DAQ channels "
                            "are integer counts")
        if sig.is_multiplexer or sig.multiplexer_ids:
            raise UserError(f"{path}: {msg.name}.{sig.name} is multiplexed; not supported")
        rate, timeout = _rate_timeout(msg)
        ml = messages.setdefault(msg.name, MessageLayout(
            msg.name, msg.frame_id, msg.length, [], rate, timeout, msg.is_extended_frame
        ))
        ml.signals.append(SignalLayout(
            ch, sig.start, sig.length, sig.byte_order, sig.is_signed, sig.name, *_plausible(sig)
        ))
        raw_min, raw_max = _raw_range(sig)
        toml += [f"[daq.{ch}]", f"scale = {float(sig.scale)!r}", f"offset = {float(sig.offset)!r}",
                 f"raw_min = {raw_min}", f"raw_max = {raw_max}", ""]
    layout = Layout(bitrate, list(messages.values()))
    return layout_to_dict(layout), "\n".join(toml)


def _channel_of(name: str, mapping: dict[str, str]) -> str | None:
    for ch, sig in mapping.items():
        if sig == name:
            return ch
    low = name.lower().removesuffix("_raw")
    if low in CHANNEL_NAMES and low not in mapping:
        return low
    return None


def _rate_timeout(msg: Message) -> tuple[float, float]:
    comment = msg.comment or ""
    rate = _RATE.search(comment)
    timeout = _TIMEOUT.search(comment)
    if rate:
        rate_hz = float(rate.group(1))
    elif msg.cycle_time:
        rate_hz = 1000.0 / msg.cycle_time
    else:
        rate_hz = 3000.0
    timeout_ms = float(timeout.group(1)) if timeout else max(5.0, 5 * 1000.0 / rate_hz)
    return rate_hz, timeout_ms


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


__all__ = ["LAYOUT_FORMAT", "export_dbc", "import_dbc", "to_cantools"]
