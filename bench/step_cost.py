"""Step cost of the chained 1 kHz model: generated C vs CasADi from Python vs plain numpy."""

from __future__ import annotations

import re
import subprocess
import time
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from bench.common import BENCH_BUILD, ROOT, compile_harness, log
from sewt.codegen.config import Config
from sewt.codegen.pipeline import Layout, ensure_built
from sewt.codegen.profiles import scenario_profile

ARITHMETIC = {ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_DIV, ca.OP_NEG, ca.OP_SQ, ca.OP_TWICE,
              ca.OP_FABS, ca.OP_FLOOR}
COMPARE = {ca.OP_FMIN, ca.OP_FMAX, ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NOT, ca.OP_IF_ELSE_ZERO}
FLOPS_PER_CYCLE = 16  # x86-64 with AVX2 + 2 FMA ports, double precision: the usual peak


def op_counts(fn: ca.Function) -> dict[str, int]:
    ids = [fn.instruction_id(k) for k in range(fn.n_instructions())]
    return {"flops": sum(i in ARITHMETIC for i in ids),
            "compare_select": sum(i in COMPARE for i in ids)}


def cpu_peak_flops() -> tuple[float, str]:
    text = Path("/proc/cpuinfo").read_text()
    mhz = max(float(m) for m in re.findall(r"cpu MHz\s*:\s*([\d.]+)", text))
    model = re.search(r"model name\s*:\s*(.+)", text)
    return mhz * 1e6 * FLOPS_PER_CYCLE, (model.group(1) if model else "?")


def c_step_ns(gen_dir: Path, profile: np.ndarray, tag: str, repeats: int = 20,
              runs: int = 5, median: bool = False) -> float:
    """Mean ns per step of the harness (or, `median`, the median of single timed steps),
    the best of `runs` runs."""
    exe = compile_harness(ROOT / "bench" / "c" / "step_bench.c", gen_dir,
                          BENCH_BUILD / f"step_bench_{tag}")
    data = BENCH_BUILD / f"profile_{tag}.bin"
    np.ascontiguousarray(profile, dtype="<f8").tofile(data)
    field = 2 if median else 0
    figures = [float(subprocess.run([str(exe), str(data), str(repeats)], check=True,
                                    capture_output=True, text=True).stdout.split()[field])
               for _ in range(runs)]
    return min(figures)


def casadi_step_ns(fn: ca.Function, profile: np.ndarray, x0, p) -> float:
    x = np.asarray(x0, dtype=float)
    n = min(len(profile), 5000)
    t0 = time.perf_counter()
    for row in profile[:n]:
        x_next, _ = fn(x, row, p)
        x = x_next
    return (time.perf_counter() - t0) / n * 1e9


def numpy_step_ns(defs, profile: np.ndarray) -> tuple[float, float]:
    from bench.numpy_step import NumpyChain, check_against

    model = defs.model
    chain = NumpyChain(defs)
    worst = check_against(chain, model.function, profile[:3000],
                          model.initial_state(), model.param_values())
    chain.reset()
    n = min(len(profile), 5000)
    t0 = time.perf_counter()
    for row in profile[:n]:
        chain.step(row)
    return (time.perf_counter() - t0) / n * 1e9, worst


def run() -> dict[str, Any]:
    pipe = ensure_built(Config(), Layout(ROOT / "build"))
    defs = pipe.defs
    profile = scenario_profile(defs, 1).inputs
    log("step cost: C harness")
    c_ns = c_step_ns(pipe.generated.out_dir, profile, "default")
    log("step cost: CasADi from Python")
    model = defs.model
    cas_ns = casadi_step_ns(model.function, profile, model.initial_state(),
                            model.param_values())
    log("step cost: numpy")
    np_ns, np_err = numpy_step_ns(defs, profile)
    ops = op_counts(model.function)
    peak, cpu = cpu_peak_flops()
    achieved = ops["flops"] / (c_ns * 1e-9)
    return {
        "step_c_ns": round(c_ns, 1),
        "step_casadi_ns": round(cas_ns, 1),
        "step_numpy_ns": round(np_ns, 1),
        "step_flops": ops["flops"],
        "step_compare_select_ops": ops["compare_select"],
        "speedup_vs_casadi": round(cas_ns / c_ns, 1),
        "speedup_vs_numpy": round(np_ns / c_ns, 1),
        "step_fraction_of_peak": achieved / peak,
        "step_fraction_of_period": c_ns * 1e-9 / defs.config.timing.ts_s,
        "numpy_max_abs_diff_rad": np_err,
        "cpu": cpu,
        "peak_assumption": f"{FLOPS_PER_CYCLE} DP FLOP/cycle at the max cpu MHz listed",
    }
