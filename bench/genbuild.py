"""Time of `sewt generate` + `sewt build` (library, sewt-target, A2L) of the default setup,
from an empty build root, cold and warm.

cold: an empty object cache (codegen/object_cache.py) — every object compiled, the A2L
parsed from DWARF; warm: a fresh build root again, with the cache the cold run filled (what
every later generate + build of unchanged definitions costs; a change recompiles the
objects that can read a changed file: the generated ones and the runtime that includes
them). Best of 3 each. Wall time on a loaded
machine mostly measures the load: the CPU seconds of the two processes and their children
(user + system) are given beside it.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from typing import Any

from bench.common import BENCH_BUILD


def _once(root: Any, cache: Any) -> tuple[float, float]:
    shutil.rmtree(root, ignore_errors=True)
    env = {**os.environ, "SEWT_OBJECT_CACHE": str(cache)}
    before = os.times()
    t0 = time.perf_counter()
    for verb in (["generate", "--out", str(root / "gen")], ["build", "--build-dir", str(root)]):
        subprocess.run([sys.executable, "-m", "sewt.host.cli", *verb], check=True,
                       capture_output=True, env=env)
    wall = time.perf_counter() - t0
    after = os.times()
    cpu = (after.children_user - before.children_user
           + after.children_system - before.children_system)
    return wall, cpu


def run(repeats: int = 3) -> dict[str, Any]:
    root = BENCH_BUILD / "genbuild"
    cache = BENCH_BUILD / "genbuild-object-cache"
    cold, warm = [], []
    for _ in range(repeats):
        shutil.rmtree(cache, ignore_errors=True)
        cold.append(_once(root, cache))
    for _ in range(repeats):
        warm.append(_once(root, cache))
    best_cold, best_warm = min(cold), min(warm)
    return {"generate_build_s": round(best_warm[0], 2),
            "generate_build_cpu_s": round(best_warm[1], 2),
            "generate_build_cold_s": round(best_cold[0], 2),
            "generate_build_cold_cpu_s": round(best_cold[1], 2),
            "generate_build_method": ("sewt generate + sewt build, fresh build root, best of "
                                      f"{repeats}; generate_build_s with the object cache of "
                                      "an earlier build (content hash), _cold with none; "
                                      "_cpu_s: user+system seconds")}


if __name__ == "__main__":
    print(run())
