"""Options shared by several verbs, so they are spelled the same everywhere.

Imports nothing heavy at module level: the one-shot operator verbs use `add_build_dir`, and
`sewt status` must not pay for pydantic or CasADi (issue 14).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from sewt import outputs
from sewt.errors import UserError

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


GUST_HZ_DEFAULT = 8.5  # the first bending mode
GUST_SCENARIOS = (3, 4)


def add_gust_hz(p: argparse.ArgumentParser) -> None:
    p.add_argument("--gust-hz", type=float, metavar="F",
                   help=f"scenarios 3 and 4: gust frequency in Hz (default {GUST_HZ_DEFAULT:g}, "
                   "the first bending mode; for a frequency sweep)")


def gust_hz_of(command: str, scenario: int, args: argparse.Namespace) -> float:
    """--gust-hz checked against the sweep's range (NaN refused too: the comparison is
    false). Gust options given for a scenario without a gust are ignored, with a warning
    rather than an error: such a run exited 0 before and still does, but a sweep over
    scenarios 1 and 2 must not look as if it flew the gust."""
    hz = GUST_HZ_DEFAULT if args.gust_hz is None else args.gust_hz
    if not 0.1 <= hz <= 100.0:
        raise UserError(f"--gust-hz {hz}: expected 0.1 <= Hz <= 100")
    given = [flag for flag, value in (("--gust-hz", args.gust_hz),
                                      ("--gust-amplitude", getattr(args, "gust_amplitude", None)))
             if value is not None]
    if given and scenario not in GUST_SCENARIOS:
        print(f"{command}: {' and '.join(given)} ignored: scenario {scenario} has no gust "
              f"(the gust flies in scenarios {' and '.join(map(str, GUST_SCENARIOS))})",
              file=sys.stderr)
    return hz


def config_of(args: argparse.Namespace) -> Config:
    from sewt.codegen.config import load_config

    return load_config(args.config)


def layout_of(args: argparse.Namespace) -> Layout:
    from sewt.codegen.pipeline import Layout

    return Layout(args.build_dir)


class Progress:
    """Progress of a long verb on stderr (stdout stays the result): a rich bar, or a spinner
    when the total is unknown, on a terminal; plain lines (start, every 10 %, end) when stderr
    is not one — a log file gets a few lines, not thousands of redraws."""

    def __init__(self, label: str, total: float | None = None, unit: str = "s") -> None:
        self.label, self.total, self.unit = label, total, unit
        self.stream = sys.stderr
        self.tty = self.stream.isatty()
        self._bar: object = None
        self._task: object = None
        self._shown = -1
        self._t0 = 0.0

    def __enter__(self) -> Progress:
        import time

        self._t0 = time.monotonic()
        if self.tty:
            try:
                from rich.console import Console
                from rich.progress import BarColumn, SpinnerColumn, TextColumn, TimeElapsedColumn
                from rich.progress import Progress as Bar
            except ImportError:
                self.tty = False
            else:
                columns = [SpinnerColumn(), TextColumn("{task.description}")]
                if self.total is not None:
                    columns += [BarColumn(), TextColumn("{task.completed:.0f}/{task.total:.0f} "
                                                        f"{self.unit}")]
                bar = Bar(*columns, TimeElapsedColumn(), console=Console(file=self.stream),
                          transient=True)
                bar.start()
                self._task = bar.add_task(self.label, total=self.total)
                self._bar = bar
                return self
        print(f"{self.label} …", file=self.stream, flush=True)
        return self

    def update(self, done: float) -> None:
        if self._bar is not None:
            self._bar.update(self._task, completed=done)  # type: ignore[attr-defined]
            return
        if self.total:
            tenth = int(10 * min(done / self.total, 1.0))
            if tenth > self._shown and tenth < 10:
                self._shown = tenth
                if tenth:
                    print(f"{self.label}: {10 * tenth} % ({done:.0f}/{self.total:.0f} "
                          f"{self.unit})", file=self.stream, flush=True)

    def __exit__(self, *exc: object) -> None:
        import time

        if self._bar is not None:
            self._bar.stop()  # type: ignore[attr-defined]
        state = "stopped" if exc[0] is not None else "done"
        print(f"{self.label}: {state} after {time.monotonic() - self._t0:.1f} s",
              file=self.stream, flush=True)
