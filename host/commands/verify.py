"""sewt verify [--steps N] [--seed S] [--cc CC [--runner CMD]] [--config FILE] [--build-dir DIR]"""

from __future__ import annotations

import argparse
import re
import shlex
import shutil
import sys

from sewt.codegen.build import build_runner
from sewt.codegen.chain import build_definitions
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import ensure_generated
from sewt.codegen.runner import RunnerLibrary
from sewt.codegen.verify import verify
from sewt.errors import UserError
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
    p.add_argument("--cc", metavar="CC",
                   help="verify a stand-alone build by this (cross) compiler with the pinned "
                   "flags, e.g. aarch64-linux-gnu-gcc, instead of the host shared library")
    p.add_argument("--runner", metavar="CMD",
                   help="command that runs the --cc executable, e.g. qemu-aarch64")
    p.add_argument("--quiet", action="store_true", help="print only the result line")
    p.set_defaults(func=run)


def _library(args: argparse.Namespace) -> ModelLibrary | RunnerLibrary:
    layout, cfg = layout_of(args), config_of(args)
    if args.cc is None:
        if args.runner:
            raise UserError("--runner needs --cc (the compiler whose executable it runs)")
        return ModelLibrary.ensure(cfg, layout)
    runner = shlex.split(args.runner) if args.runner else []
    if runner and shutil.which(runner[0]) is None:
        raise UserError(f"runner '{runner[0]}' not found (install it, e.g. qemu-user)")
    defs = build_definitions(cfg)
    generated, _ = ensure_generated(defs, layout.gen)
    tag = re.sub(r"[^A-Za-z0-9_.-]", "_", args.cc)
    exe = build_runner(generated.out_dir, layout.root / "cross" / tag, args.cc)
    return RunnerLibrary(exe, defs, runner)


def run(args: argparse.Namespace) -> int:
    if args.steps < 0:
        raise UserError("--steps must be >= 0")
    lib = _library(args)
    say = (lambda _m: None) if args.quiet else (lambda m: print(f"  {m}", file=sys.stderr))
    report = verify(lib, args.steps, args.seed, progress=say)
    print(report.line())
    return 0 if report.mismatch is None else 1
