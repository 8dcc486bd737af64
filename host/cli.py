"""`sewt`: the command line. Each verb lives in a module under host/commands/.

The registry is lazy: `VERBS` holds each verb's name and one-line help, and a verb's module
(`sewt.host.commands.<name>`, or the one `MODULES` names for verbs that share a module) is
imported only when that verb is selected, so `sewt --help`, `--version` and the one-shot
operator verbs do not pay for CasADi, SciPy or matplotlib. To add a verb: a module with
`register(subparsers)` (which adds its parser and sets `func`, taking the parsed arguments
and returning the exit code) and one line in `VERBS`.

A UserError anywhere becomes one line on stderr and exit code 2, and so does an argparse
error (no usage block); nothing else is caught, so real bugs keep their traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from typing import NoReturn

from sewt import __version__
from sewt.errors import UserError
from sewt.outputs import PLAIN

# Order is the order of `sewt --help`: the user's workflow.
VERBS: dict[str, str] = {
    "demo": "generate, build, verify, run the four scenarios in SIL",
    "design": "synthesise the robust inner-loop controller for a wing",
    "generate": "generate C for every block and the chained model",
    "build": "compile the generated C and the target executable",
    "verify": "prove the generated C bit-exact against CasADi",
    "sil": "run a paper scenario in SIL against the stand-in wing",
    "dbc": "export the DAQ CAN messages as DBC, or import a lab's DBC",
    "vwt": "run the virtual wind tunnel (stand-in wing at 3 kHz)",
    "load": "deploy and start sewt-target with the XCP host link",
    "supervise": "hold the XCP link, serve the one-shot verbs (sewt load)",
    "station": "the operator station in the browser (PFD, plots, arming, calibration)",
    "status": "one line: state, faults, TET, DAQ freshness, link",
    "arm": "arm the target (every arming check must hold)",
    "disarm": "disarm the target: flaps to neutral (no key needed)",
    "ack": "acknowledge a fault (FAULT -> DISARMED once it is gone)",
    "reset": "model states to their initial values (DISARMED only)",
    "ctrl": "switch the controller on or off",
    "gla": "switch gust load alleviation on or off",
    "stick": "pilot stick: roll-rate command in °/s (± the A2L bound)",
    "get": "read an A2L parameter or measurement (--list: all names)",
    "set": "write a parameter (bounds checked, at a step boundary)",
    "monitor": "live terminal view of the target (1 kHz DAQ)",
    "fly": "fly the target from the keyboard or a joystick (80x24)",
    "record": "record every signal of the live target at 1 kHz (MDF4)",
    "plot": "PNG figures (as the paper's Figs. 11-14) of a recording",
    "replay": "prove a recording bit-exact against the definitions (post-test proof)",
    "scenario": "run a paper scenario against the live target",
    "analyze": "linear analysis of the closed loop (margins, envelope)",
    "campaign": "envelope sweep or Monte Carlo of the SIL on Dask",
}

# Verbs whose module is not sewt.host.commands.<verb>.
MODULES: dict[str, str] = {
    **dict.fromkeys(["status", "arm", "disarm", "ack", "reset", "ctrl", "gla", "stick", "get",
                     "set"], "operate"),
    "fly": "monitor",
    "plot": "record",
}

DESCRIPTION = "Simulation-enhanced wind tunnel toolchain: Python/CasADi → verified C."


class Parser(argparse.ArgumentParser):
    """argparse whose errors are one line (the usage is one `--help` away)."""

    def error(self, message: str) -> NoReturn:
        _, plain, text = message.partition(PLAIN)
        if plain:  # an output path refused while parsing: the same line as a UserError
            self.exit(2, f"{self.prog}: {text}\n")
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def module_of(verb: str) -> str:
    return f"sewt.host.commands.{MODULES.get(verb, verb)}"


def _top() -> tuple[Parser, argparse._SubParsersAction]:
    top = Parser(prog="sewt", description=DESCRIPTION)
    top.add_argument("--version", action="version", version=f"sewt {__version__}")
    sub = top.add_subparsers(dest="verb", metavar="VERB", required=True,
                             title="verbs (sewt VERB --help for each)")
    return top, sub


def _selected(argv: list[str]) -> str | None:
    """The first non-option word of the command line (the verb, if the user gave one)."""
    for word in argv:
        if not word.startswith("-"):
            return word
        if word in ("-h", "--help", "--version"):
            return None
    return None


def parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser for this command line: the selected verb's module in full, every other verb
    as its name and help only (without importing its module)."""
    top, sub = _top()
    verb = _selected(sys.argv[1:] if argv is None else argv)
    if verb is not None and verb not in VERBS:
        import difflib

        close = difflib.get_close_matches(verb, VERBS, n=2)
        hint = f": did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
        top.error(f"unknown verb '{verb}'{hint}")
    if verb is None:
        for name, what in VERBS.items():
            sub.add_parser(name, help=what, add_help=False)
        return top
    importlib.import_module(module_of(verb)).register(sub)
    return top


def _quiet_stdout() -> None:
    """The reader of stdout went away (`sewt build | head -1`): no traceback at exit."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())


def _run(argv: list[str] | None) -> int:
    args = parser(argv).parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except UserError as exc:
        print(f"sewt {args.verb}: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"sewt {args.verb}: interrupted", file=sys.stderr)
        return 130


def main(argv: list[str] | None = None) -> int:
    try:
        try:
            code = _run(argv)
        except SystemExit:  # argparse: --help, --version, a usage error
            sys.stdout.flush()
            raise
        sys.stdout.flush()  # here, so that a closed pipe is caught below, not at exit
        return code
    except BrokenPipeError:
        _quiet_stdout()
        return 1


if __name__ == "__main__":
    sys.exit(main())
