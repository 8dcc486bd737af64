"""Step cost against inner-loop controller order: how big a controller fits the 1 kHz budget.

Each order is generated and built from scratch (timed, object cache off), then stepped by
the C harness.
Above codegen/state_space.py's threshold the dense products are loops over constant arrays:
the cost should grow as n² (`cost_exponent`, the log-log slope over the loop-path rows).
`max_order_at_10pct` is measured: after the sweep, orders are probed (grown by half until
one misses the budget, then bisected to `RESOLUTION`), each one built and stepped.
"""

from __future__ import annotations

import math
import os
import shutil
import time
from typing import Any

import numpy as np

from bench.common import BENCH_BUILD, log
from bench.step_cost import c_step_ns
from sewt.codegen import object_cache, state_space
from sewt.codegen.config import Config
from sewt.codegen.design_file import Design
from sewt.codegen.pipeline import Layout, ensure_built
from sewt.codegen.profiles import scenario_profile

ORDERS = [10, 25, 50, 100, 200, 300]
BUDGET_FRACTION = 0.10
RESOLUTION = 25  # the measured maximum order is exact to this many states
MAX_PROBE_ORDER = 1600
# Step cost: the median of PROFILE_STEPS single timed steps of scenario 1, the best of RUNS
# runs: on a loaded machine a step interrupted by other work is one slow sample, so the
# figure stays the code's cost, not the machine's load.
PROFILE_STEPS = 2000
RUNS = 5


def random_design(order: int, seed: int = 0) -> Design:
    """A dense, stable discrete controller of the given order (worst case: no zeros)."""
    rng = np.random.default_rng(seed + order)
    q, _ = np.linalg.qr(rng.normal(size=(order, order)))
    a = q @ np.diag(rng.uniform(0.9, 0.999, order)) @ q.T
    return Design(name=f"bench-order-{order}", a=a, b=rng.normal(0, 1e-3, (order, 6)),
                  c=rng.normal(0, 1e-3, (4, order)), d=rng.normal(0, 1e-3, (4, 6)),
                  ts_s=0.001, description="benchmark only")


def measure(order: int, profile: np.ndarray | None,
            tag: str = "") -> tuple[dict[str, Any], np.ndarray]:
    """Generate + build one order from an empty folder (timed), then time its step."""
    folder = BENCH_BUILD / f"order_{order}{tag}"
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir(parents=True)
    design_path = folder / "design.json"
    random_design(order).save(design_path)
    cfg = Config.model_validate({"inner_loop": {"design_file": str(design_path)}})
    saved = os.environ.get(object_cache.ENV)
    os.environ[object_cache.ENV] = "off"  # every object compiled: the cold figure
    try:
        c0, t0 = os.times(), time.perf_counter()
        pipe = ensure_built(cfg, Layout(folder))
        t_build, c1 = time.perf_counter() - t0, os.times()
        cpu = sum(getattr(c1, f) - getattr(c0, f)
                  for f in ("user", "system", "children_user", "children_system"))
    finally:
        if saved is None:
            os.environ.pop(object_cache.ENV)
        else:
            os.environ[object_cache.ENV] = saved
    if profile is None:
        profile = scenario_profile(pipe.defs, 1).inputs[:PROFILE_STEPS]
    ns = c_step_ns(pipe.generated.out_dir, profile, f"order_{order}{tag}", repeats=1, runs=RUNS,
                   median=True)
    row = {"order": order, "step_ns": round(ns, 1), "generate_build_s": round(t_build, 1),
           "generate_build_cpu_s": round(cpu, 1),
           "fraction_of_period": ns * 1e-9 / cfg.timing.ts_s,
           "path": "loops" if state_space.use_loops(order) else "sx"}
    log(f"scale: order {order} ({row['path']}): {ns:.0f} ns/step "
        f"(generate+build {t_build:.1f} s)")
    return row, profile


THRESHOLD_ORDERS = [32, 64, 96]


def threshold_sweep(profile: np.ndarray, orders: list[int] = THRESHOLD_ORDERS) -> list[Any]:
    """Both paths at each order (the threshold forced either way): generate + build time and
    step cost, the figures the automatic choice rests on."""
    rows = []
    saved = state_space.LOOP_ORDER_THRESHOLD
    try:
        for order in orders:
            for path, threshold in (("sx", order), ("loops", order - 1)):
                state_space.LOOP_ORDER_THRESHOLD = threshold
                row, _ = measure(order, profile, f"_{path}")
                rows.append(row)
    finally:
        state_space.LOOP_ORDER_THRESHOLD = saved
    return rows


def cost_exponent(rows: list[dict[str, Any]]) -> float | None:
    """Slope of log(step) against log(order) over the loop-path rows of order ≥ 50 (below,
    the rest of the chain's fixed cost hides the products)."""
    pts = [(r["order"], r["step_ns"]) for r in rows if r["path"] == "loops" and r["order"] >= 50]
    if len(pts) < 2:
        return None
    x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return round(float(np.polyfit(x, y, 1)[0]), 2)


def _fits(row: dict[str, Any]) -> bool:
    return bool(row["fraction_of_period"] <= BUDGET_FRACTION)


def search_max_order(rows: list[dict[str, Any]], profile: np.ndarray) -> tuple[int, list[Any]]:
    """The largest order measured to fit, bracketed by a measured order that does not."""
    probes: list[dict[str, Any]] = []
    seen = {r["order"]: r for r in rows}
    fit = max((o for o, r in seen.items() if _fits(r)), default=0)
    miss = min((o for o, r in seen.items() if not _fits(r) and o > fit), default=None)
    while miss is None and fit and fit < MAX_PROBE_ORDER:
        order = int(math.ceil(fit * 1.5 / RESOLUTION) * RESOLUTION)
        row, _ = measure(order, profile)
        probes.append(row)
        seen[order] = row
        fit, miss = (order, None) if _fits(row) else (fit, order)
    while miss is not None and miss - fit > RESOLUTION:
        order = int(round((fit + miss) / 2 / RESOLUTION) * RESOLUTION)
        if order in (fit, miss):
            break
        row, _ = measure(order, profile)
        probes.append(row)
        fit, miss = (order, miss) if _fits(row) else (fit, order)
    return fit, probes


def run(orders: list[int] = ORDERS) -> dict[str, Any]:
    rows: list[dict[str, Any]] = []
    profile = None
    for order in orders:
        row, profile = measure(order, profile)
        rows.append(row)
    assert profile is not None
    best, probes = search_max_order(rows, profile)
    threshold = threshold_sweep(profile)
    last = rows[-1]
    budget_ns = BUDGET_FRACTION * 1e9 * Config().timing.ts_s
    extrapolated = int(last["order"] * (budget_ns / last["step_ns"]) ** 0.5)
    return {"scale": rows, "scale_probes": probes, "max_order_at_10pct": best,
            "scale_method": (f"each order generated + built from an empty folder (timed), "
                             f"then the chained model stepped by bench/c/step_bench.c: median "
                             f"of {PROFILE_STEPS} single timed steps of scenario 1, best of "
                             f"{RUNS} runs; "
                             f"max_order_at_10pct: probed and bisected to {RESOLUTION} "
                             "states, every probe built and measured"),
            "max_order_at_10pct_extrapolated": extrapolated,
            "scale_cost_exponent": cost_exponent(rows + probes),
            "scale_loop_threshold_order": state_space.LOOP_ORDER_THRESHOLD,
            "scale_threshold_sweep": threshold}


def main() -> None:
    print(run())


if __name__ == "__main__":
    main()
