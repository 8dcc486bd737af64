"""Step cost against inner-loop controller order: how big a controller fits the 1 kHz budget."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from bench.common import BENCH_BUILD, log
from bench.step_cost import c_step_ns
from sewt.codegen.config import Config
from sewt.codegen.design_file import Design
from sewt.codegen.pipeline import Layout, ensure_built
from sewt.codegen.profiles import scenario_profile

ORDERS = [10, 25, 50, 100]  # order 200 compiles for minutes (SX scalarises): --orders
BUDGET_FRACTION = 0.10


def random_design(order: int, seed: int = 0) -> Design:
    """A dense, stable discrete controller of the given order (worst case: no zeros)."""
    rng = np.random.default_rng(seed + order)
    q, _ = np.linalg.qr(rng.normal(size=(order, order)))
    a = q @ np.diag(rng.uniform(0.9, 0.999, order)) @ q.T
    return Design(name=f"bench-order-{order}", a=a, b=rng.normal(0, 1e-3, (order, 6)),
                  c=rng.normal(0, 1e-3, (4, order)), d=rng.normal(0, 1e-3, (4, 6)),
                  ts_s=0.001, description="benchmark only")


def run(orders: list[int] = ORDERS) -> dict[str, Any]:
    rows = []
    profile = None
    for order in orders:
        folder = BENCH_BUILD / f"order_{order}"
        folder.mkdir(parents=True, exist_ok=True)
        design_path = folder / "design.json"
        random_design(order).save(design_path)
        cfg = Config.model_validate({"inner_loop": {"design_file": str(design_path)}})
        t0 = time.perf_counter()
        pipe = ensure_built(cfg, Layout(folder))
        t_build = time.perf_counter() - t0
        if profile is None:
            profile = scenario_profile(pipe.defs, 1).inputs[:5000]
        ns = c_step_ns(pipe.generated.out_dir, profile, f"order_{order}", repeats=4)
        rows.append({"order": order, "step_ns": round(ns, 1), "generate_build_s": round(t_build, 1),
                     "fraction_of_period": ns * 1e-9 / cfg.timing.ts_s})
        log(f"scale: order {order}: {ns:.0f} ns/step (generate+build {t_build:.1f} s)")
    fits = [r["order"] for r in rows if r["fraction_of_period"] <= BUDGET_FRACTION]
    # Cost grows with order^2 (dense A); extrapolate from the largest measured point.
    last = rows[-1]
    budget_ns = BUDGET_FRACTION * 1e9 * Config().timing.ts_s
    extrapolated = int(last["order"] * (budget_ns / last["step_ns"]) ** 0.5)
    return {"scale": rows, "max_order_at_10pct": max(fits) if fits else 0,
            "max_order_at_10pct_extrapolated": extrapolated}


def main() -> None:
    print(run())


if __name__ == "__main__":
    main()
