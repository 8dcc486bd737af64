"""Options shared by several verbs, so they are spelled the same everywhere.

Imports nothing heavy at module level: the one-shot operator verbs use `add_build_dir`, and
`sewt status` must not pay for pydantic or CasADi (issue 14).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from sewt import outputs

if TYPE_CHECKING:
    from sewt.codegen.config import Config
    from sewt.codegen.pipeline import Layout

DEFAULT_BUILD = Path("build")  # as sewt.paths.DEFAULT_BUILD, without importing sewt.codegen


def add_config(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="FILE", help="TOML configuration (default: built-in)")


def add_build_dir(p: argparse.ArgumentParser, output: bool = False) -> None:
    """`output`: the verb writes into DIR, so DIR is checked before any work starts."""
    p.add_argument(
        "--build-dir", metavar="DIR", type=outputs.directory if output else Path,
        default=str(DEFAULT_BUILD),  # a string: argparse checks a default too
        help=f"build root: generated C in DIR/gen, library in DIR/lib (default {DEFAULT_BUILD})",
    )


def add_allow_unstable(p: argparse.ArgumentParser) -> None:
    p.add_argument("--allow-unstable-design", action="store_true",
                   help="generate even when the design's discrete inner loop is unstable with "
                   "its stated plant (for research; the SIL will show it)")


def check_design(args: argparse.Namespace, cfg: Config) -> None:
    """Refuse a closed-loop-unstable inner-loop design before generating (issue 14)."""
    if getattr(args, "allow_unstable_design", False):
        return
    from sewt.codegen.design_file import check_closed_loop, load_design, resolve

    source = cfg.inner_loop.design_file
    check_closed_loop(load_design(source, cfg.timing.ts_s), str(resolve(source)))


def port(text: str) -> int:
    """argparse type: a UDP port, 0 (any free one) to 65535."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a port number 0..65535") from None
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"{value}: expected a port number 0..65535")
    return value


def endpoint(text: str) -> str:
    """argparse type: HOST:PORT of a UDP peer (the port 1..65535)."""
    host, sep, number = text.rpartition(":")
    if not sep or not number.isdigit() or not 0 < int(number) < 65536:
        raise argparse.ArgumentTypeError(f"{text!r}: expected HOST:PORT, port 1..65535")
    import socket

    try:
        socket.getaddrinfo(host or "127.0.0.1", int(number), type=socket.SOCK_DGRAM)
    except OSError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: unknown host ({exc.strerror})") from None
    return text


def positive(text: str) -> float:
    """argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (value > 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"{text!r}: expected a finite number > 0")
    return value


def config_of(args: argparse.Namespace) -> Config:
    from sewt.codegen.config import load_config

    return load_config(args.config)


def layout_of(args: argparse.Namespace) -> Layout:
    from sewt.codegen.pipeline import Layout

    return Layout(args.build_dir)
