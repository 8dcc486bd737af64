"""sewt dbc export FILE | sewt dbc import FILE [--map CH=SIGNAL ...] [--out DIR]"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from sewt import outputs
from sewt.codegen.interfaces import build_interfaces, bus_load
from sewt.codegen.interfaces.dbc import export_dbc, import_dbc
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
        "case-insensitive, '_raw' suffix allowed, or --map). Writes DIR/can_layout.json and "
        "DIR/daq.toml: put the [daq] section of daq.toml into your config.",
    )
    im.add_argument("file", type=Path, metavar="FILE", help="the lab's DBC")
    im.add_argument("--map", action="append", default=[], metavar="CHANNEL=SIGNAL",
                    help="take SIGNAL for CHANNEL (repeatable)")
    im.add_argument("--bitrate", type=int, default=1_000_000, help="bus bitrate (default 1e6)")
    im.add_argument("--out", type=outputs.directory, default=".", metavar="DIR",
                    help="where to write can_layout.json and daq.toml (default .)")
    im.set_defaults(func=run_import)


def run_export(args: argparse.Namespace) -> int:
    defs = build_interfaces(config_of(args))
    export_dbc(defs.can, args.file)
    for warning in defs.warnings:
        print(f"warning: {warning}")
    n = len(defs.can.messages)
    print(f"wrote {args.file}: {n} DAQ messages, bus load {100 * bus_load(defs.can):.0f} % "
          f"at {defs.can.bitrate} bit/s")
    return 0


def _mapping(items: list[str]) -> dict[str, str]:
    out = {}
    for item in items:
        ch, sep, sig = item.partition("=")
        if not sep or not ch or not sig:
            raise UserError(f"--map {item!r}: expected CHANNEL=SIGNAL")
        out[ch] = sig
    return out


def run_import(args: argparse.Namespace) -> int:
    layout, toml = import_dbc(args.file, _mapping(args.map), args.bitrate)
    layout_path = args.out / "can_layout.json"
    toml_path = args.out / "daq.toml"
    try:
        args.out.mkdir(parents=True, exist_ok=True)
        layout_path.write_text(json.dumps(layout, indent=2) + "\n", encoding="utf-8")
        toml_path.write_text(toml.replace("LAYOUT_PATH", str(layout_path.resolve())) + "\n",
                             encoding="utf-8")
    except OSError as exc:
        raise UserError(f"{args.out}: cannot write the imported layout: {exc.strerror}") from None
    # validate what was written exactly as a build would read it
    from sewt.codegen.config import load_config

    defs = build_interfaces(load_config(toml_path))
    for warning in defs.warnings:
        print(f"warning: {warning}")
    print(f"wrote {layout_path} and {toml_path}: {len(defs.can.messages)} messages, "
          f"bus load {100 * bus_load(defs.can):.0f} % at {defs.can.bitrate} bit/s")
    return 0
