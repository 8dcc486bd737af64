"""sewt verify [--steps N] [--seed S] [--config FILE] [--build-dir DIR]"""

from __future__ import annotations

import argparse
import sys

from sewt.codegen.library import ModelLibrary
from sewt.codegen.verify import verify
from sewt.host.commands._common import add_build_dir, add_config, config_of, layout_of


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "verify", help="prove the generated C bit-exact against the CasADi definitions",
        description="Generate and build if missing or stale, then run the chained model and "
        "each block alone over the paper's three scenarios and seeded random inputs in C and "
        "in CasADi, comparing every output and state by IEEE-754 bit pattern. Exit 0 when "
        "all match, 1 at the first mismatch (block, step, signal, both values in hex).",
    )
    add_config(p)
    add_build_dir(p)
    p.add_argument("--steps", type=int, default=100_000, metavar="N",
                   help="random chained-model steps, on top of the scenarios (default 100000)")
    p.add_argument("--seed", type=int, default=1, metavar="S", help="random seed (default 1)")
    p.add_argument("--quiet", action="store_true", help="print only the result line")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.steps < 0:
        print("sewt verify: --steps must be >= 0", file=sys.stderr)
        return 2
    lib = ModelLibrary.ensure(config_of(args), layout_of(args))
    say = (lambda _m: None) if args.quiet else (lambda m: print(f"  {m}", file=sys.stderr))
    report = verify(lib, args.steps, args.seed, progress=say)
    print(report.line())
    return 0 if report.mismatch is None else 1
