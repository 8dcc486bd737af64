"""A design file flown through the SIL scenarios on its wing (`sewt design --verify`): what
`sewt sil N --config C --wing W` says for each N, C naming the design, without writing C.
A design tuned on the linear loop can still fail a scenario's acceptance, whose figures are
taken in the time domain (20 m/s wing, `--tune-loop`: inner/outer GLA flap 0.065 in the
SIL where the tuning's 8.5 Hz figure said 0.053)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from sewt.codegen.config import Config
from sewt.host.sil import metrics, runner, session
from sewt.host.wing.model import WingModel

SCENARIOS = (1, 2, 3, 4)
# the figures each scenario's acceptance is about, shown next to its verdict
FIGURES = {
    1: ("phi_overshoot_deg", "p_max_deg_s", "inner_outer_ratio"),
    2: ("rate_rms_error_deg_s", "rate_max_abs_error_deg_s", "p_max_deg_s"),
    3: ("gla_rms_reduction", "gla_flap_peak_deg", "inner_over_outer_gla"),
    4: ("engage_flap_jump_deg", "engage_flap_peak_deg"),
}


def with_design(cfg: Config, design_path: Path) -> Config:
    return cfg.model_copy(update={"inner_loop": cfg.inner_loop.model_copy(
        update={"design_file": str(design_path.resolve())})})


def fly(cfg: Config, design_path: Path, wing: WingModel, build_root: Path,
        on_scenario: Callable[[int], None] | None = None) -> dict[str, dict[str, Any]]:
    """{"1": {"accepted": …, figure: value, …}, …}; one library built for all four."""
    flown = with_design(cfg, design_path)
    instances = runner.library_instances(flown, build_root)
    out: dict[str, dict[str, Any]] = {}
    for i, n in enumerate(SCENARIOS, 1):
        res = session.run(flown, n, wing, instances)
        out[str(n)] = {"accepted": res.accepted, "acceptance": metrics.ACCEPTANCE[n],
                       **{k: res.metrics[k] for k in FIGURES[n]}}
        if on_scenario is not None:
            on_scenario(i)
    return out


def lines(flown: dict[str, dict[str, Any]]) -> list[str]:
    """One line per scenario: verdict and the figures its acceptance is about."""
    rows = []
    for n, r in flown.items():
        figs = ", ".join(f"{k} {r[k]:.4g}" for k in FIGURES[int(n)])
        verdict = "accepted" if r["accepted"] else f"NOT accepted ({r['acceptance']})"
        rows.append(f"  sil {n}: {verdict}; {figs}")
    return rows
