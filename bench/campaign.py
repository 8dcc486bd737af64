"""`sewt campaign` throughput: cases/s with 1 vs 2 local Dask workers, and the engine's
per-case overhead against the bare SIL case measured in the same run.

The bare case is the same case function in this process, no Dask (before and after the
engine runs). The engine's overhead is what the campaign spends per case beyond the case
itself: the 1-worker campaign's time per case minus the case time its worker measured
(scheduling, transfer, the table). On a shared machine the bare time moves with the load;
the overhead, taken from the same run of the same worker, much less."""

from __future__ import annotations

import os
import shutil
import time
from pathlib import Path
from typing import Any

from bench.common import BENCH_BUILD, log
from sewt.host.campaign import case, engine, spec
from sewt.host.campaign.store import Store

CASES = 12
SPEC = f"""\
[campaign]
scenario = 3
title = "bench"

[[vary]]
key = "scenario.frequency_hz"
range = [7.0, 10.0, {CASES}]
"""


def _bare(tasks: list[dict[str, Any]]) -> float:
    """Mean seconds per case, run in this process on the already built library."""
    t0 = time.perf_counter()
    for t in tasks:
        row = case.run_case(t)
        assert row["error"] is None, row["error"]
    return (time.perf_counter() - t0) / len(tasks)


def _engine(s: spec.Spec, workers: int, out: Path) -> tuple[float, float, float]:
    """(startup s, compute s, mean case wall s as the workers measured it)."""
    shutil.rmtree(out, ignore_errors=True)
    store = Store(out)
    with open(os.devnull, "w") as quiet:
        computed, cached, n, startup_s, compute_s = engine.compute(s, store, workers, None,
                                                                   quiet)
    assert (computed, cached, n) == (len(s.tasks), 0, workers)
    walls = store.read().column("wall_s").to_pylist()
    return startup_s, compute_s, sum(walls) / len(walls)


def run() -> dict[str, Any]:
    root = BENCH_BUILD / "campaign"
    root.mkdir(parents=True, exist_ok=True)
    os.environ["SEWT_CAMPAIGN_BUILD"] = str(root / "sil")  # the workers inherit it
    p = root / "bench.toml"
    p.write_text(SPEC)
    s = spec.load(p)
    case.run_case(s.tasks[0])  # build the library once; every measurement reuses it
    load0 = os.getloadavg()[0]
    bare0 = _bare(s.tasks)
    log(f"campaign: bare case {bare0:.3f} s")
    start1, comp1, worker1 = _engine(s, 1, root / "out1")
    log(f"campaign: 1 worker {CASES / comp1:.3f} cases/s (startup {start1:.1f} s)")
    start2, comp2, _ = _engine(s, 2, root / "out2")
    log(f"campaign: 2 workers {CASES / comp2:.3f} cases/s (startup {start2:.1f} s)")
    bare1 = _bare(s.tasks)
    bare = (bare0 + bare1) / 2
    overhead = comp1 / CASES - worker1
    return {
        "campaign_cases": CASES,
        "campaign_bare_case_s": round(bare, 4),
        "campaign_bare_case_s_before_after": [round(bare0, 4), round(bare1, 4)],
        "campaign_1w_cases_per_s": round(CASES / comp1, 4),
        "campaign_2w_cases_per_s": round(CASES / comp2, 4),
        "campaign_speedup_2w_over_1w": round(comp1 / comp2, 3),
        "campaign_worker_case_s": round(worker1, 4),
        "campaign_overhead_per_case_s": round(overhead, 4),
        "campaign_overhead_fraction_of_case": round(overhead / bare, 4),
        "campaign_startup_s_1w_2w": [round(start1, 2), round(start2, 2)],
        "campaign_loadavg_1min_before_after": [round(load0, 2),
                                               round(os.getloadavg()[0], 2)],
    }
