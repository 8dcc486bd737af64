"""sewt replay REC.mf4 [--json] [--config FILE] [--build-dir DIR] [--casadi-only]"""

from __future__ import annotations

import argparse
from pathlib import Path

from sewt import strict_json
from sewt.paths import DEFAULT_BUILD


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "replay", help="prove a recording bit-exact: re-run the model over its inputs",
        description="Re-run the current CasADi definitions and the generated library over "
        "the model inputs recorded per step (by `sewt record`, `sewt scenario run` or `sewt "
        "sil N --record`), with the recorded parameter writes at the steps they took "
        "effect, from the recorded start state, and compare every output and state with "
        "the recorded ones by IEEE-754 bit pattern. Exit 0: 'replay bit-exact: N steps, S "
        "signals, 0 mismatches'; exit 1: the first mismatch (step, signal, both values in "
        "hex), or gaps in the recording's step counter (steps not proven); exit 2: the "
        "recording's definition hash is not the current definitions' (both named).",
    )
    p.add_argument("file", type=Path, metavar="REC.mf4", help="the recording")
    p.add_argument("--config", metavar="FILE",
                   help="TOML configuration the definitions come from (default: built-in); "
                   "the one the recording was made with")
    p.add_argument(
        "--build-dir", metavar="DIR", type=Path, default=DEFAULT_BUILD,
        help=f"build root; the library is built under DIR/sil/ (default {DEFAULT_BUILD})")
    p.add_argument("--casadi-only", action="store_true",
                   help="replay with CasADi's own evaluation only (no compiler needed)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from sewt.codegen.chain import build_definitions
    from sewt.codegen.config import load_config
    from sewt.codegen.generate import definition_sha256
    from sewt.host.recording import read_mf4
    from sewt.host.replay import check_definitions, replay

    rec = read_mf4(args.file)
    cfg = load_config(args.config)
    defs = build_definitions(cfg)
    check_definitions(args.file, rec, definition_sha256(defs),
                      f"config {args.config}" if args.config else "built-in config")
    library = None
    if not args.casadi_only:
        from sewt.host.sil.runner import library_instances

        library = library_instances(cfg, args.build_dir)[0]
    res = replay(args.file, rec, defs.model, library)
    if args.json:
        print(strict_json.dumps({"file": str(args.file), "line": res.line(), **res.doc()}))
    else:
        print(res.line())
    return 0 if res.mismatch is None and res.gaps == 0 else 1
