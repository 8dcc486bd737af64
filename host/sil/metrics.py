"""The scenario figures of merit; names are a contract (`sewt sil N --json`), degrees out."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from sewt.codegen.config import Config
from sewt.host.sil.runner import Trace
from sewt.host.sil.scenarios import Scenario

D = 180.0 / math.pi


def _flaps(tr: Trace) -> np.ndarray:
    return np.column_stack([tr[f"flap{i}_cmd_rad"] for i in range(1, 5)]) * D


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else 0.0


def _rate_rms_error(tr: Trace) -> float:
    return _rms((tr["phi_dot_ref_rad_s"] - tr["p_rad_s"]) * D)


def scenario1(tr: Trace, sc: Scenario, cfg: Config) -> dict[str, Any]:
    phi = tr["phi_rad"] * D
    f = _flaps(tr)
    roll = (tr.t_s >= sc.stick_on_s) & (tr.t_s < sc.stick_off_s)
    inner, outer = _rms(f[roll, :2]), _rms(f[roll, 2:])
    return {
        "phi_max_deg": float(phi.max()),
        "phi_overshoot_deg": float(phi.max() - cfg.pilot.bank_limit_deg),
        "phi_final_deg": float(phi[-1]),
        "rate_rms_error_deg_s": _rate_rms_error(tr),
        "flap_max_deg": float(np.abs(f).max()),
        "inner_outer_ratio": inner / outer if outer > 0 else math.inf,
        "inner_flap_max_deg": float(np.abs(f[:, :2]).max()),
        "outer_flap_max_deg": float(np.abs(f[:, 2:]).max()),
        "mx_tracking_rms_error_nm": _rms(tr["mx_cmd_wt_nm"] - tr["mx_wt_nm"]),
    }


def scenario2(tr: Trace, sc: Scenario, cfg: Config) -> dict[str, Any]:
    phi = tr["phi_rad"] * D
    f = _flaps(tr)
    return {
        "phi_max_abs_deg": float(np.abs(phi).max()),
        "rate_rms_error_deg_s": _rate_rms_error(tr),
        "rate_max_abs_error_deg_s": float(np.abs((tr["phi_dot_ref_rad_s"] - tr["p_rad_s"]) * D)
                                          .max()),
        "flap_max_deg": float(np.abs(f).max()),
        "inner_flap_max_deg": float(np.abs(f[:, :2]).max()),
        "outer_flap_max_deg": float(np.abs(f[:, 2:]).max()),
    }


def gla_windows(sc: Scenario) -> tuple[tuple[float, float], tuple[float, float]]:
    """Steady windows: gust fully up and controller off; controller on after a 4 s settle
    (the slow tracking modes excited by the switch-on have died out)."""
    return (2.0, sc.t_switch_s), (sc.t_switch_s + 4.0, sc.duration_s)


def gla(t: np.ndarray, mx_nm: np.ndarray, flaps_deg: np.ndarray,
        off_s: tuple[float, float], on_s: tuple[float, float]) -> dict[str, Any]:
    """The GLA figures from a roll moment and flap trace, SIL or recorded alike (one
    definition, so live and SIL results compare like with like)."""
    off = (t >= off_s[0]) & (t < off_s[1])
    on = (t >= on_s[0]) & (t < on_s[1])
    # gust-induced part: the moment about its own mean in each window
    rms_off = float(np.std(mx_nm[off])) if off.any() else 0.0
    rms_on = float(np.std(mx_nm[on])) if on.any() else 0.0
    outer = float(np.abs(flaps_deg[on, 2:]).max()) if on.any() else 0.0
    inner = float(np.abs(flaps_deg[on, :2]).max()) if on.any() else 0.0
    return {
        "gla_rms_reduction": 1.0 - rms_on / rms_off if rms_off > 0 else 0.0,
        "gla_flap_max_deg": outer,
        "inner_flap_gla_max_deg": inner,
        "inner_over_outer_gla": inner / outer if outer > 0 else math.inf,
        "mx_gust_rms_off_nm": rms_off,
        "mx_gust_rms_on_nm": rms_on,
        "window_off_s": list(off_s),
        "window_on_s": list(on_s),
    }


def scenario3(tr: Trace, sc: Scenario, cfg: Config) -> dict[str, Any]:
    (a0, a1), (b0, b1) = gla_windows(sc)
    t = tr.t_s
    off = (t >= a0) & (t < a1)
    on = (t >= b0) & (t < b1)
    m = gla(t, tr["mx_wt_nm"], _flaps(tr), (a0, a1), (b0, b1))
    m["m_wr_x_rms_reduction"] = 1.0 - float(np.std(tr.m_wr_x_nm[on]) / np.std(tr.m_wr_x_nm[off]))
    m["gust_amplitude_m_s"] = float(np.abs(tr.gust_m_s[off]).max())
    m["gust_frequency_hz"] = sc.gust_frequency_hz
    return m


def compute(tr: Trace, sc: Scenario, cfg: Config) -> dict[str, Any]:
    fn = {1: scenario1, 2: scenario2, 3: scenario3}[sc.number]
    return fn(tr, sc, cfg)


ACCEPTANCE = {
    1: "Φ reaches 60° (overshoot ≤ 1°), settles at 35° ± 0.5°, flaps within ±15°, "
       "inner/outer 1.6–2.4",
    2: "|Φ| ≤ 35°, rate tracking error stated",
    3: "gla_rms_reduction ≥ 0.66, gla_flap_max_deg ≤ 8, inner flaps unused (≤ 5 % of outer)",
}


def accepted(number: int, m: dict[str, Any], cfg: Config) -> bool:
    if number == 1:
        return (abs(m["phi_overshoot_deg"]) <= 1.0 and m["phi_max_deg"] >= cfg.pilot.bank_limit_deg
                - 0.5 and abs(m["phi_final_deg"] - cfg.pilot.rcah_limit_deg) <= 0.5
                and m["flap_max_deg"] <= cfg.inner_loop.flap_limit_deg
                and 1.6 <= m["inner_outer_ratio"] <= 2.4)
    if number == 2:
        return m["phi_max_abs_deg"] <= cfg.pilot.rcah_limit_deg
    return (m["gla_rms_reduction"] >= 0.66 and m["gla_flap_max_deg"] <= 8.0
            and m["inner_over_outer_gla"] <= 0.05)
