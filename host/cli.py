"""`sewt`: the command line. Each verb lives in its own module under host/commands/.

A verb module exposes `register(subparsers)`, which adds its parser and sets `func`
(taking the parsed arguments, returning the exit code). A UserError anywhere becomes one
line on stderr and exit code 2; nothing else is caught, so real bugs keep their traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from sewt import __version__
from sewt.errors import UserError

# Order is the order of `sewt --help`: the user's workflow.
VERBS = ["demo", "design", "generate", "build", "verify", "sil", "dbc", "vwt", "load", "operate",
         "monitor", "record", "scenario", "supervise", "station", "analyze", "campaign"]


def parser() -> argparse.ArgumentParser:
    top = argparse.ArgumentParser(
        prog="sewt",
        description="Simulation-enhanced wind tunnel toolchain: Python/CasADi → verified C.",
    )
    top.add_argument("--version", action="version", version=f"sewt {__version__}")
    sub = top.add_subparsers(dest="verb", metavar="VERB", required=True)
    for verb in VERBS:
        importlib.import_module(f"sewt.host.commands.{verb}").register(sub)
    return top


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except UserError as exc:
        print(f"sewt {args.verb}: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"sewt {args.verb}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
