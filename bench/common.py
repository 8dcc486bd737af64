"""Shared helpers for the benchmarks: building bench harnesses with the pinned flags."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sewt.codegen.build import CASADI_EXTRA, PINNED_CFLAGS, default_cc  # noqa: E402

BENCH_BUILD = ROOT / "build" / "bench"


def compile_harness(source: Path, gen_dir: Path, exe: Path, cc: str | None = None) -> Path:
    """Harness + every generated .c, pinned flags (the ones the target is built with)."""
    cc = cc or default_cc()
    exe.parent.mkdir(parents=True, exist_ok=True)
    cmd = [cc, *PINNED_CFLAGS, *CASADI_EXTRA, f"-I{gen_dir}", str(source),
           *map(str, sorted(gen_dir.glob("sewt_*.c"))), "-o", str(exe), "-lm"]
    subprocess.run(cmd, check=True)
    return exe


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)
