"""Time of `sewt generate` + `sewt build` for the default setup, from an empty build root."""

from __future__ import annotations

import shutil
import subprocess
import sys
import time
from typing import Any

from bench.common import BENCH_BUILD


def run() -> dict[str, Any]:
    root = BENCH_BUILD / "genbuild"
    times = []
    for _ in range(3):
        shutil.rmtree(root, ignore_errors=True)
        t0 = time.perf_counter()
        for verb in (["generate", "--out", str(root / "gen")], ["build", "--build-dir", str(root)]):
            subprocess.run([sys.executable, "-m", "sewt.host.cli", *verb], check=True,
                           capture_output=True)
        times.append(time.perf_counter() - t0)
    return {"generate_build_s": round(min(times), 2)}
