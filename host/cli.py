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
         "monitor", "record", "scenario", "supervise", "analyze", "campaign"]


def parser(verbs: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser with `verbs` registered (default all of them)."""
    top = argparse.ArgumentParser(
        prog="sewt",
        description="Simulation-enhanced wind tunnel toolchain: Python/CasADi → verified C.",
    )
    top.add_argument("--version", action="version", version=f"sewt {__version__}")
    sub = top.add_subparsers(dest="verb", metavar="VERB", required=True)
    for verb in verbs or VERBS:
        importlib.import_module(f"sewt.host.commands.{verb}").register(sub)
    return top


def _verbs_for(argv: list[str]) -> list[str]:
    """Only the verb being run is imported (each verb pulls in its own libraries: python-
    control, asammdf, cantools... seconds of imports); `--help`, no verb or an unknown one
    register them all, so help and errors read as before."""
    first = argv[0] if argv else ""
    return [first] if first in VERBS else VERBS


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    args = parser(_verbs_for(argv)).parse_args(argv)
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
