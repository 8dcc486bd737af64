"""sewt dbc export FILE | sewt dbc import FILE [--map CH=[MESSAGE.]SIGNAL ...]
[--rate MESSAGE=HZ ...] [--assume-unit CH=UNIT ...] [--bitrate B] [--out DIR]"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
from pathlib import Path

from sewt import atomic, outputs
from sewt.codegen.interfaces import build_interfaces, bus_load
from sewt.codegen.interfaces.dbc import (
    DEFAULT_RATE_HZ,
    cycle_time_ms,
    export_dbc,
    read_lab_dbc,
)
from sewt.errors import UserError
from sewt.host.commands._common import add_config, config_of


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "dbc", help="export the DAQ CAN messages as DBC, or map a lab's DBC onto them",
        description="DAQ CAN definitions <-> DBC (through cantools). The numbers (scale, "
        "offset, raw range) are those of the config's [daq] section, which daq_map uses.",
    )
    verbs = p.add_subparsers(dest="dbc_verb", metavar="ACTION", required=True)
    ex = verbs.add_parser("export", help="write the DAQ messages of the config as DBC")
    add_config(ex)
    ex.add_argument("file", type=outputs.file, metavar="FILE", help="DBC file to write")
    ex.set_defaults(func=run_export)
    im = verbs.add_parser(
        "import", help="map a lab's DBC onto the DAQ channels by name",
        description="Match the DBC's signals to the DAQ channels (balance_mx, acc1..acc4; "
        "case-insensitive, '_raw' suffix allowed, or --map). Units are converted to the "
        "channel's (N*m, m/s^2; e.g. g x 9.80665) or refused. Writes DIR/can_layout.json and "
        "DIR/daq.toml (nothing on any error): put the [daq] section of daq.toml into your "
        "config.",
    )
    im.add_argument("file", type=Path, metavar="FILE", help="the lab's DBC")
    im.add_argument("--map", action="append", default=[], metavar="CHANNEL=[MESSAGE.]SIGNAL",
                    help="take SIGNAL for CHANNEL; MESSAGE.SIGNAL where the name is in "
                    "several messages (repeatable)")
    im.add_argument("--rate", action="append", default=[], metavar="MESSAGE=HZ",
                    help="the rate of MESSAGE (repeatable); without one and without a cycle "
                    f"time in the DBC a message is taken at {DEFAULT_RATE_HZ:g} Hz (stated)")
    im.add_argument("--assume-unit", action="append", default=[], metavar="CHANNEL=UNIT",
                    help="the unit CHANNEL's DBC signal is in, where the DBC's is missing or "
                    "unknown (repeatable; e.g. acc1=g)")
    im.add_argument("--bitrate", type=int, default=1_000_000, help="bus bitrate (default 1e6)")
    im.add_argument("--out", type=outputs.directory, default=".", metavar="DIR",
                    help="where to write can_layout.json and daq.toml (default .)")
    im.set_defaults(func=run_import)


def run_export(args: argparse.Namespace) -> int:
    defs = build_interfaces(config_of(args))
    export_dbc(defs.can, args.file)
    for m in defs.can.messages:
        ms = cycle_time_ms(m.rate_hz)
        if ms != 1000.0 / m.rate_hz:
            print(f"note: {m.name}: GenMsgCycleTime {ms} ms stands for {m.rate_hz:g} Hz (whole "
                  f"ms only); the exact rate is in SewtRateHz")
    for warning in defs.warnings:
        print(f"warning: {warning}")
    n = len(defs.can.messages)
    print(f"wrote {args.file}: {n} DAQ messages, bus load {100 * bus_load(defs.can):.0f} % "
          f"at {defs.can.bitrate} bit/s")
    return 0


def _pairs(items: list[str], flag: str, what: str) -> dict[str, str]:
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key or not value:
            raise UserError(f"{flag} {item!r}: expected {what}")
        out[key] = value
    return out


def _mapping(items: list[str]) -> dict[str, str]:
    return _pairs(items, "--map", "CHANNEL=SIGNAL or CHANNEL=MESSAGE.SIGNAL")


def _rates(items: list[str]) -> dict[str, float]:
    out = {}
    for name, text in _pairs(items, "--rate", "MESSAGE=HZ").items():
        try:
            hz = float(text)
        except ValueError:
            raise UserError(f"--rate {name}={text}: '{text}' is not a number of Hz") from None
        if not (math.isfinite(hz) and hz > 0):
            raise UserError(f"--rate {name}={text}: must be a positive number of Hz")
        out[name] = hz
    return out


def _write(out_dir: Path, layout: dict, toml: str) -> tuple[Path, Path]:
    layout_path, toml_path = out_dir / "can_layout.json", out_dir / "daq.toml"
    out_dir.mkdir(parents=True, exist_ok=True)
    atomic.write_text(layout_path, json.dumps(layout, indent=2) + "\n")
    atomic.write_text(toml_path, toml.replace("LAYOUT_PATH", str(layout_path.resolve())) + "\n")
    return layout_path, toml_path


def run_import(args: argparse.Namespace) -> int:
    got = read_lab_dbc(args.file, _mapping(args.map), args.bitrate, _rates(args.rate),
                       _pairs(args.assume_unit, "--assume-unit", "CHANNEL=UNIT"))
    # validate exactly as a build would read it, from a scratch copy: nothing is written
    # to DIR unless it is valid (bus load included)
    from sewt.codegen.config import load_config

    for note in got.notes:  # stated even when the check below refuses (e.g. the bus load)
        print(f"note: {note}")
    with tempfile.TemporaryDirectory(prefix="sewt-dbc-") as scratch:
        _, toml_scratch = _write(Path(scratch), got.layout, got.toml)
        try:
            defs = build_interfaces(load_config(toml_scratch))
        except UserError as exc:
            if not got.assumed_rates or "bus load" not in str(exc):
                raise
            raise UserError(f"{exc} ({DEFAULT_RATE_HZ:g} Hz assumed for "
                            f"{', '.join(got.assumed_rates)}: no cycle time in the DBC; "
                            "--rate MESSAGE=HZ sets it)") from None
    try:
        layout_path, toml_path = _write(args.out, got.layout, got.toml)
    except OSError as exc:
        raise UserError(f"{args.out}: cannot write the imported layout: {exc.strerror}") from None
    for warning in defs.warnings:
        print(f"warning: {warning}")
    print(f"wrote {layout_path} and {toml_path}: {len(defs.can.messages)} messages, "
          f"bus load {100 * bus_load(defs.can):.0f} % at {defs.can.bitrate} bit/s")
    return 0
