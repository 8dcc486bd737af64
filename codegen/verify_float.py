"""A float build (casadi_real = float, for MCUs without a double FPU) against the double model.

Not a bit-exact claim: single precision rounds differently at every operation. The claim is
a stated tolerance: over the paper's three scenario profiles, every output of the chained
model stays within FLOAT_TOLERANCE of that output's range in the double model.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sewt.codegen.build import build_runner
from sewt.codegen.chain import Definitions
from sewt.codegen.pipeline import ensure_generated
from sewt.codegen.profiles import scenario_profile
from sewt.codegen.runner import RunnerLibrary
from sewt.codegen.verify import casadi_run

FLOAT_TOLERANCE = 0.01  # of each output's range over the run


@dataclass(frozen=True)
class FloatReport:
    steps: int
    signals: int
    worst_fraction: float
    worst_signal: str
    worst_scenario: int
    worst_abs: float

    @property
    def ok(self) -> bool:
        return self.worst_fraction <= FLOAT_TOLERANCE

    def line(self) -> str:
        verdict = "within" if self.ok else "OUTSIDE"
        return (f"float: 1 blocks, {self.steps} steps, {self.signals} signals, max error "
                f"{100 * self.worst_fraction:.3g} % of range ({self.worst_signal}, scenario "
                f"{self.worst_scenario}, {self.worst_abs:.3g} abs), {verdict} the "
                f"{100 * FLOAT_TOLERANCE:g} % tolerance")


def verify_float(defs: Definitions, root: Path, cc: str, runner: list[str]) -> FloatReport:
    generated, _ = ensure_generated(defs, root / "gen", "float")
    exe = build_runner(generated.out_dir, root / "runner", cc)
    inst = RunnerLibrary(exe, defs, runner).instance("model")
    model = defs.model
    worst = (0.0, "", 0, 0.0)
    steps = 0
    for scenario in (1, 2, 3):
        u = scenario_profile(defs, scenario).inputs
        inst.reset()
        y32, _ = inst.run_with_states(u)
        y64, _ = casadi_run(model, np.array(model.initial_state()), u,
                            np.array(model.param_values()))
        err = np.abs(y32 - y64).max(axis=0)
        span = np.ptp(y64, axis=0)
        flat = np.where(err > 1e-9, np.inf, 0.0)  # a constant output must stay constant
        frac = np.where(span > 0, err / np.where(span > 0, span, 1.0), flat)
        i = int(np.argmax(frac))
        if frac[i] >= worst[0]:
            worst = (float(frac[i]), model.outputs[i].name, scenario, float(err[i]))
        steps += len(u)
    return FloatReport(steps, len(model.outputs), *worst)
