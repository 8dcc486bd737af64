"""Shared helpers for the benchmarks: building bench harnesses with the pinned flags."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sewt.codegen.build import PINNED_CFLAGS, default_cc  # noqa: E402

BENCH_BUILD = ROOT / "build" / "bench"


def compile_harness(source: Path, gen_dir: Path, exe: Path, cc: str | None = None) -> Path:
    """Harness, pinned flags, linked with the objects `sewt build` already compiled (a large
    controller takes minutes to compile: do it once)."""
    cc = cc or default_cc()
    exe.parent.mkdir(parents=True, exist_ok=True)
    objects = sorted((gen_dir.parent / "lib" / "obj").glob("*sewt_*.o"))  # <folder>_<stem>.o
    if not objects:
        raise FileNotFoundError(f"{gen_dir.parent / 'lib' / 'obj'}: run sewt build first")
    cmd = [cc, *PINNED_CFLAGS, f"-I{gen_dir}", str(source), *map(str, objects),
           "-o", str(exe), "-lm"]
    subprocess.run(cmd, check=True)
    return exe


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)
