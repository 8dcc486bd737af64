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


LIMIT_CYCLE_DEG = 0.5      # a flap still swinging more than ± this after settling is one
RATE_OVERSHOOT = 1.1       # p may exceed the stick limit by 10 % (p_ref: not at all)
RATE_RMS_OF_LIMIT = 0.2    # scenario 2: rate-tracking RMS ≤ 20 % of the stick limit ...
RATE_MAX_OF_LIMIT = 0.5    # ... and its largest error ≤ 50 %
GLA_FLAP_PEAK_DEG = 8.0
GLA_LATE_S = 2.0          # the end of the on window a switch-on transient is judged against
ENGAGE_JUMP_DEG, ENGAGE_PEAK_DEG = 0.5, 5.0
ENGAGE_JUMP_S, ENGAGE_PEAK_S = 0.2, 2.0


def peak_abs(x: np.ndarray) -> float:
    """Largest magnitude of a signal (0 for an empty one)."""
    return float(np.abs(x).max()) if x.size else 0.0


def oscillation_amplitude(x: np.ndarray) -> float:
    """Half the peak-to-peak swing of each column, the largest over the columns: a settled
    signal gives ≈ 0, a limit cycle pinned at ±15° gives 15."""
    if x.size == 0:
        return 0.0
    x = x.reshape(len(x), -1)
    return float(np.max(x.max(axis=0) - x.min(axis=0)) / 2.0)


def largest_step(x: np.ndarray) -> float:
    """Largest change from one sample to the next over all columns."""
    if len(x) < 2:
        return 0.0
    x = x.reshape(len(x), -1)
    return float(np.abs(np.diff(x, axis=0)).max())


def rms_change(x: np.ndarray, off: np.ndarray, on: np.ndarray) -> float:
    """Relative change of the fluctuation (std about the window mean) from `off` to `on`:
    +0.2 = 20 % more."""
    base = float(np.std(x[off])) if off.any() else 0.0
    return float(np.std(x[on])) / base - 1.0 if base > 0 else 0.0


def _limit_cycle(flaps_deg: np.ndarray, settled: np.ndarray) -> dict[str, Any]:
    amplitude = oscillation_amplitude(flaps_deg[settled])
    return {"limit_cycle": amplitude, "no_limit_cycle": amplitude <= LIMIT_CYCLE_DEG}


def _rate_limit(tr: Trace) -> dict[str, float]:
    return {"p_max_deg_s": peak_abs(tr["p_rad_s"]) * D,
            "p_ref_max_deg_s": peak_abs(tr["phi_dot_ref_rad_s"]) * D}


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
        **_rate_limit(tr),
        **_limit_cycle(f, tr.t_s >= sc.settled_s),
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
        **_rate_limit(tr),
        **_limit_cycle(f, tr.t_s >= sc.settled_s),
    }


def gla_windows(sc: Scenario) -> tuple[tuple[float, float], tuple[float, float]]:
    """Steady windows: gust fully up and controller off; controller on after a 4 s settle
    (the slow tracking modes excited by the switch-on have died out)."""
    return (2.0, sc.t_switch_s), (sc.t_switch_s + 4.0, sc.duration_s)


def whole_periods(t: np.ndarray, window_s: tuple[float, float],
                  gust_hz: float | None) -> np.ndarray:
    """The window's samples, cut to the most whole gust periods from its start. The std
    about the window's mean of a sine over a fraction of a period more is off by up to
    ≈ 1.5 % for the 4 s windows (1.6 Hz: 6.4 periods), enough to move a closed/open ratio
    across a bound; at 8.5 Hz the 4 s windows hold 34 periods and nothing is cut."""
    a, b = window_s
    if gust_hz is not None and gust_hz > 0:
        # n periods of samples end half a step before a + n T (34 periods of 8.5 Hz: 4.0 s)
        b = a + math.floor((b - a) * gust_hz + 1e-6) / gust_hz - 0.5 * _step_s(t)
    return (t >= a) & (t < b)


def _step_s(t: np.ndarray) -> float:
    return float(t[1] - t[0]) if t.size > 1 else 0.0


def gla(t: np.ndarray, mx_nm: np.ndarray, flaps_deg: np.ndarray,
        off_s: tuple[float, float], on_s: tuple[float, float],
        gust_hz: float | None = None) -> dict[str, Any]:
    """The GLA figures from a roll moment and flap trace, SIL or recorded alike (one
    definition, so live and SIL results compare like with like). The steady figures use the
    windows (the RMS over their whole gust periods when `gust_hz` is given); the peaks take
    the whole on phase from the switch-on (the end of `off_s`)."""
    on = (t >= on_s[0]) & (t < on_s[1])
    switched_on = (t >= off_s[1]) & (t < on_s[1])
    # gust-induced part: the moment about its own mean in each window
    rms_off_mask, rms_on_mask = whole_periods(t, off_s, gust_hz), whole_periods(t, on_s, gust_hz)
    rms_off = float(np.std(mx_nm[rms_off_mask])) if rms_off_mask.any() else 0.0
    rms_on = float(np.std(mx_nm[rms_on_mask])) if rms_on_mask.any() else 0.0
    outer = float(np.abs(flaps_deg[on, 2:]).max()) if on.any() else 0.0
    inner = float(np.abs(flaps_deg[on, :2]).max()) if on.any() else 0.0
    steady = max(outer, inner)
    peak = peak_abs(flaps_deg[switched_on])
    late = (t >= on_s[1] - GLA_LATE_S) & (t < on_s[1])  # the on window's settled end
    settled = peak_abs(flaps_deg[late]) if late.any() else 0.0
    return {
        "gla_rms_reduction": 1.0 - rms_on / rms_off if rms_off > 0 else 0.0,
        "gla_flap_max_deg": outer,
        "inner_flap_gla_max_deg": inner,
        "inner_over_outer_gla": inner / outer if outer > 0 else math.inf,
        "mx_gust_rms_off_nm": rms_off,
        "mx_gust_rms_on_nm": rms_on,
        "window_off_s": list(off_s),
        "window_on_s": list(on_s),
        "rms_window_off_s": _span(t, rms_off_mask),
        "rms_window_on_s": _span(t, rms_on_mask),
        "gla_flap_peak_deg": peak,
        "inner_flap_gla_peak_deg": peak_abs(flaps_deg[switched_on, :2]),
        # the switch-on's flap peak over the steady in-window one, − 1: 0 = no transient
        "gla_switch_on_overshoot": peak / steady - 1.0 if steady > 0 else math.inf,
        # the same against the window's last GLA_LATE_S: a transient still decaying at the
        # window's start is in the window's maximum, not in this one's reference
        "gla_switch_on_overshoot_settled": peak / settled - 1.0 if settled > 0 else math.inf,
    }


def _span(t: np.ndarray, mask: np.ndarray) -> list[float]:
    """[first, end) of a mask's samples in s: the end is one step past the last."""
    if not mask.any():
        return [0.0, 0.0]
    return [float(t[mask][0]), float(t[mask][-1]) + _step_s(t)]


def scenario3(tr: Trace, sc: Scenario, cfg: Config) -> dict[str, Any]:
    (a0, a1), (b0, b1) = gla_windows(sc)
    t = tr.t_s
    off = whole_periods(t, (a0, a1), sc.gust_frequency_hz)
    on = whole_periods(t, (b0, b1), sc.gust_frequency_hz)
    m = gla(t, tr["mx_wt_nm"], _flaps(tr), (a0, a1), (b0, b1), sc.gust_frequency_hz)
    m["m_wr_x_rms_reduction"] = 1.0 - float(np.std(tr.m_wr_x_nm[on]) / np.std(tr.m_wr_x_nm[off]))
    m["gust_amplitude_m_s"] = float(np.abs(tr.gust_m_s[off]).max())
    m["gust_frequency_hz"] = sc.gust_frequency_hz
    m["torsion_rms_change"] = rms_change(tr.m_wr_y_nm, off, on)
    return m


def scenario4(tr: Trace, sc: Scenario, cfg: Config) -> dict[str, Any]:
    """The flaps around engagement; the jump counts from the last disengaged step."""
    f, t, te = _flaps(tr), tr.t_s, sc.t_engage_s
    k = int(np.searchsorted(t, te - 1e-9))
    before = t < te
    jump = (t >= t[max(k - 1, 0)]) & (t < te + ENGAGE_JUMP_S)
    return {
        "engage_flap_jump_deg": largest_step(f[jump]),
        "engage_flap_peak_deg": peak_abs(f[(t >= te) & (t < te + ENGAGE_PEAK_S)]),
        "engage_pdot_cmd_peak_deg_s2": peak_abs(
            tr["pdot_cmd_ac_rad_s2"][(t >= te) & (t < te + ENGAGE_PEAK_S)]) * D,
        "disengaged_flap_max_deg": peak_abs(f[before]),
        "disengaged_integrator_max_rad_s2": peak_abs(tr["correction_rad_s2"][before]),
        "disengaged_phi_max_deg": peak_abs(tr["phi_rad"][before]) * D,
        "phi_after_engage_max_deg": peak_abs(tr["phi_rad"][~before]) * D,
        **_rate_limit(tr),
        "t_engage_s": te,
    }


def compute(tr: Trace, sc: Scenario, cfg: Config) -> dict[str, Any]:
    fn = {1: scenario1, 2: scenario2, 3: scenario3, 4: scenario4}[sc.number]
    return fn(tr, sc, cfg)


ACCEPTANCE = {
    1: "Φ reaches 60° (overshoot ≤ 1°), settles at 35° ± 0.5°, flaps within ±15°, "
       "inner/outer 1.6–2.4, p_ref ≤ stick limit, p ≤ 1.1 × stick limit, no limit cycle "
       f"(flaps settled within ±{LIMIT_CYCLE_DEG}°)",
    2: "|Φ| ≤ 35°, rate-tracking error RMS ≤ 20 % and max ≤ 50 % of the stick limit, "
       "p_ref ≤ stick limit, p ≤ 1.1 × stick limit, no limit cycle",
    3: "gla_rms_reduction ≥ 0.66, gla_flap_max_deg ≤ 8, gla_flap_peak_deg (switch-on "
       "included) ≤ 8, inner flaps unused (≤ 5 % of outer)",
    4: f"engage_flap_jump_deg ≤ {ENGAGE_JUMP_DEG}, engage_flap_peak_deg ≤ {ENGAGE_PEAK_DEG}",
}


def _rate_ok(m: dict[str, Any], cfg: Config) -> bool:
    limit = cfg.pilot.stick_rate_limit_deg_s
    return (m["p_ref_max_deg_s"] <= limit and m["p_max_deg_s"] <= RATE_OVERSHOOT * limit
            and m["no_limit_cycle"])


def accepted(number: int, m: dict[str, Any], cfg: Config) -> bool:
    limit = cfg.pilot.stick_rate_limit_deg_s
    if number == 1:
        return (abs(m["phi_overshoot_deg"]) <= 1.0 and m["phi_max_deg"] >= cfg.pilot.bank_limit_deg
                - 0.5 and abs(m["phi_final_deg"] - cfg.pilot.rcah_limit_deg) <= 0.5
                and m["flap_max_deg"] <= cfg.inner_loop.flap_limit_deg
                and 1.6 <= m["inner_outer_ratio"] <= 2.4 and _rate_ok(m, cfg))
    if number == 2:
        return (m["phi_max_abs_deg"] <= cfg.pilot.rcah_limit_deg
                and m["rate_rms_error_deg_s"] <= RATE_RMS_OF_LIMIT * limit
                and m["rate_max_abs_error_deg_s"] <= RATE_MAX_OF_LIMIT * limit
                and _rate_ok(m, cfg))
    if number == 3:
        return (m["gla_rms_reduction"] >= 0.66 and m["gla_flap_max_deg"] <= GLA_FLAP_PEAK_DEG
                and m["gla_flap_peak_deg"] <= GLA_FLAP_PEAK_DEG
                and m["inner_over_outer_gla"] <= 0.05)
    return (m["engage_flap_jump_deg"] <= ENGAGE_JUMP_DEG
            and m["engage_flap_peak_deg"] <= ENGAGE_PEAK_DEG)
