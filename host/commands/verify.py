"""sewt verify [--steps N] [--seed S] [--cc CC [--runner CMD]] [--config FILE] [--build-dir DIR]"""

from __future__ import annotations

import argparse
import re
import shlex
import shutil
import sys

from sewt.codegen.build import build_runner, default_cc
from sewt.codegen.chain import build_definitions
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import ensure_generated
from sewt.codegen.runner import RunnerLibrary
from sewt.codegen.verify import verify
from sewt.errors import UserError
from sewt.host.commands._common import add_build_dir, add_config, config_of, layout_of

DEFAULT_STEPS = 100_000


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "verify", help="prove the generated C bit-exact against the CasADi definitions",
        description="Generate and build if missing or stale, then run the chained model and "
        "each block alone over the paper's three scenarios and seeded random inputs in C and "
        "in CasADi, comparing every output and state by IEEE-754 bit pattern. Exit 0 when "
        "all match, 1 at the first mismatch (block, step, signal, both values in hex).",
    )
    add_config(p)
    add_build_dir(p, output=True)
    p.add_argument("--steps", type=int, metavar="N",
                   help="random chained-model steps, on top of the scenarios (default 100000)")
    p.add_argument("--seed", type=int, default=1, metavar="S", help="random seed (default 1)")
    p.add_argument("--cc", metavar="CC",
                   help="verify a stand-alone build by this (cross) compiler with the pinned "
                   "flags, e.g. aarch64-linux-gnu-gcc, instead of the host shared library")
    p.add_argument("--runner", metavar="CMD",
                   help="command that runs the --cc executable, e.g. qemu-aarch64")
    p.add_argument("--lockstep", action="store_true",
                   help="run the built sewt-target in lockstep, fed through UDP CAN (uneven "
                   "frame counts per step), over the scenarios and a random run with the "
                   "model's flap limits calibrated above the C limiter's, and compare every "
                   "stage (DAQ mean, command port, supervisor, model, flap limits, PWM "
                   "datagram) with an independent Python reference, bit for bit; the C limits "
                   "are read back from the executable (then --steps: steps per run, around "
                   "each scenario's first stick or controller change)")
    p.add_argument("--real", choices=["double", "float"], default="double",
                   help="float: verify a single-precision build against the double model "
                   "with a stated tolerance (not a bit-exact claim)")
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
    if shutil.which(args.cc) is None:  # before generating anything
        raise UserError(f"compiler '{args.cc}' not found (install it, e.g. "
                        "gcc-aarch64-linux-gnu)")
    defs = build_definitions(cfg)
    generated, _ = ensure_generated(defs, layout.gen)
    tag = re.sub(r"[^A-Za-z0-9_.-]", "_", args.cc)
    exe = build_runner(generated.out_dir, layout.root / "cross" / tag, args.cc)
    return RunnerLibrary(exe, defs, runner)


def _lockstep(args: argparse.Namespace, say) -> int:
    """The target executable, fed through UDP CAN, against the independent end-to-end
    reference (codegen/target_reference.py): every stage, every step, bit for bit."""
    from sewt.codegen.build_target import build_target
    from sewt.host.target_proof import check_target, lockstep_runs

    if args.cc is not None:
        raise UserError("--lockstep runs the host build; it does not take --cc")
    if args.steps == 0:
        raise UserError("--lockstep --steps must be >= 1 (steps per run)")
    layout, cfg = layout_of(args), config_of(args)
    defs = build_definitions(cfg)  # the target needs the generated C, not the library
    generated, _ = ensure_generated(defs, layout.gen)
    build_target(generated.out_dir, layout.root, default_cc())
    report = check_target(layout.root, defs, lockstep_runs(defs, args.steps, args.seed),
                          args.seed, progress=say)
    if report.moved_steps:
        say(report.summary())
    print(report.line())
    return 0 if report.mismatch is None and not report.problem else 1


def _float(args: argparse.Namespace) -> int:
    from sewt.codegen.verify_float import verify_float

    runner = shlex.split(args.runner) if args.runner else []
    cc = args.cc or default_cc()
    tag = re.sub(r"[^A-Za-z0-9_.-]", "_", cc)
    report = verify_float(build_definitions(config_of(args)),
                          layout_of(args).root / "float" / tag, cc, runner)
    print(report.line())
    return 0 if report.ok else 1


def run(args: argparse.Namespace) -> int:
    if args.steps is not None and args.steps < 0:
        raise UserError("--steps must be >= 0")
    say = (lambda _m: None) if args.quiet else (lambda m: print(f"  {m}", file=sys.stderr))
    if args.lockstep:
        return _lockstep(args, say)
    if args.real == "float":
        return _float(args)
    lib = _library(args)
    steps = DEFAULT_STEPS if args.steps is None else args.steps
    report = verify(lib, steps, args.seed, progress=say)
    print(report.line())
    return 0 if report.mismatch is None else 1
