"""Output paths checked before any work starts: one line, exit 2, nothing written.

A recording of a minute that dies at its end because `--out nodir/sub/x.mf4` cannot be
created loses the minute (issue 14). Every verb's output option goes through `file` or
`directory` — as argparse types, so the check runs while the command line is parsed —
or calls `check_file` / `check_dir` itself. The check writes nothing: it looks for the
nearest existing ancestor and asks the OS whether it could create entries there
(`os.access` also answers for a read-only file system, where root may not write either).
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable
from pathlib import Path

from sewt.errors import UserError


def _ancestor(path: Path) -> Path:
    """The nearest existing ancestor of `path` (a directory the creation would start in)."""
    parent = path.absolute().parent
    while not parent.exists():
        parent = parent.parent
    return parent


def _creatable(path: Path, what: str) -> None:
    base = _ancestor(path)
    if not base.is_dir():
        raise UserError(f"{path}: cannot write the {what}: {base} is not a directory")
    if not os.access(base, os.W_OK | os.X_OK):
        raise UserError(f"{path}: cannot write the {what}: {base} is not writable")


def check_file(path: str | Path, what: str = "output file") -> Path:
    """`path` can be written as a file (it exists as a writable file, or can be created)."""
    p = Path(path)
    if str(path) == "" or p.is_dir():
        raise UserError(f"{path}: cannot write the {what}: it is a directory, not a file name")
    if p.exists():
        if not os.access(p, os.W_OK):
            raise UserError(f"{path}: cannot write the {what}: the file is not writable")
        return p
    _creatable(p, what)
    return p


def check_dir(path: str | Path, what: str = "output folder") -> Path:
    """`path` is, or can be created as, a directory whose entries can be written."""
    p = Path(path)
    if p.exists():
        if not p.is_dir():
            raise UserError(f"{path}: cannot write the {what}: it is a file, not a directory")
        if not os.access(p, os.W_OK | os.X_OK):
            raise UserError(f"{path}: cannot write the {what}: the directory is not writable")
        return p
    _creatable(p, what)
    return p


# Marks an argparse type error whose text is already the whole one-line message
# ("FILE: cannot write the ...": as a UserError reads); sewt.host.cli.Parser prints it as is.
PLAIN = "\x00"


def _argparse_type(check: Callable[[str], Path], name: str) -> Callable[[str], Path]:
    def convert(text: str) -> Path:
        try:
            return check(text)
        except UserError as exc:
            raise argparse.ArgumentTypeError(PLAIN + str(exc)) from None

    convert.__name__ = name  # argparse names the type in its messages
    return convert


file = _argparse_type(check_file, "output file")
directory = _argparse_type(check_dir, "output folder")
