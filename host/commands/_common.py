"""Options shared by several verbs, so they are spelled the same everywhere."""

from __future__ import annotations

import argparse
from pathlib import Path

from sewt.codegen.config import Config, load_config
from sewt.codegen.pipeline import Layout
from sewt.paths import DEFAULT_BUILD


def add_config(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="FILE", help="TOML configuration (default: built-in)")


def add_build_dir(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--build-dir", metavar="DIR", type=Path, default=DEFAULT_BUILD,
        help=f"build root: generated C in DIR/gen, library in DIR/lib (default {DEFAULT_BUILD})",
    )


def config_of(args: argparse.Namespace) -> Config:
    return load_config(args.config)


def layout_of(args: argparse.Namespace) -> Layout:
    return Layout(args.build_dir)
