"""Each figure of merit against a synthetic trace whose answer is computed by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sewt.codegen.config import DEG, Config
from sewt.host.sil import metrics, scenarios
from sewt.host.sil.runner import Trace

TS = 0.001


def _trace(n: int, **signals: np.ndarray) -> Trace:
    """A trace of n steps; every model output zero unless given (SI units)."""
    names = ["flap1_cmd_rad", "flap2_cmd_rad", "flap3_cmd_rad", "flap4_cmd_rad", "phi_rad",
             "p_rad_s", "phi_dot_ref_rad_s", "mx_cmd_wt_nm", "mx_wt_nm", "pdot_cmd_ac_rad_s2",
             "correction_rad_s2"]
    out = {k: np.zeros(n) for k in names} | {k: np.asarray(v, float) for k, v in signals.items()
                                             if k in names}
    z = np.zeros(n)
    return Trace(np.arange(n) * TS, z, z, z, z, out, np.zeros((n, 4)),
                 signals.get("m_wr_x_nm", z), signals.get("m_wr_y_nm", z))


def test_peak_step_amplitude_and_rms_change_by_hand() -> None:
    x = np.array([0.0, 1.0, -3.0, 2.0])
    assert metrics.peak_abs(x) == 3.0
    assert metrics.peak_abs(np.array([])) == 0.0
    assert metrics.largest_step(x) == 5.0  # 2 − (−3)
    assert metrics.largest_step(x[:1]) == 0.0 and metrics.oscillation_amplitude(x[:0]) == 0.0
    both = np.column_stack([x, [0.0, 0.0, 0.5, 0.0]])
    assert metrics.oscillation_amplitude(both) == 2.5  # (2 − (−3)) / 2, column 1
    off, on = np.array([1, 1, 0, 0], bool), np.array([0, 0, 1, 1], bool)
    sig = np.array([1.0, -1.0, 3.0, -3.0])  # std 1 → std 3
    assert metrics.rms_change(sig, off, on) == pytest.approx(2.0)


def test_scenario1_rate_and_limit_cycle_figures() -> None:
    """p peaks at 16.2 °/s, p_ref at 15 °/s; after `settled_s` flap 1 swings ±2° (a limit
    cycle), before it a 10° transient that must not count."""
    n = 4000
    t = np.arange(n) * TS
    p = np.where(t < 1.0, 16.2, 3.0) * DEG
    p[3000] = -16.0 * DEG
    p_ref = np.minimum(t * 20.0, 15.0) * DEG
    flap1 = np.where(t < 2.0, 10.0, 2.0 * np.sin(2 * np.pi * 1.5 * t)) * DEG
    tr = _trace(n, p_rad_s=p, phi_dot_ref_rad_s=p_ref, flap1_cmd_rad=flap1,
                flap3_cmd_rad=flap1 / 2, phi_rad=np.full(n, 35 * DEG))
    sc = scenarios.Scenario(1, "synthetic", n * TS, scenarios._zero, scenarios._zero,
                            scenarios._on, scenarios._on, stick_on_s=0.0, stick_off_s=2.0,
                            settled_s=2.0)
    m = metrics.scenario1(tr, sc, Config())
    assert m["p_max_deg_s"] == pytest.approx(16.2)
    assert m["p_ref_max_deg_s"] == pytest.approx(15.0)
    assert m["limit_cycle"] == pytest.approx(2.0, rel=1e-4)  # sin peaks at ±2 within 2 s
    assert m["no_limit_cycle"] is False
    assert metrics.accepted(1, m, Config()) is False
    # the same trace with the oscillation gone, the rates inside the bounds
    p_calm = np.where(t < 1.0, 12.0, 3.0) * DEG
    p_calm[3000] = -16.0 * DEG
    calm = _trace(n, p_rad_s=p_calm, phi_dot_ref_rad_s=p_ref,
                  flap1_cmd_rad=np.where(t < 2.0, 10.0, 0.1) * DEG)
    m2 = metrics.scenario1(calm, sc, Config())
    assert m2["limit_cycle"] == pytest.approx(0.0)  # a constant 0.1° flap does not swing
    assert m2["p_max_deg_s"] == pytest.approx(16.0)  # the −16 °/s spike, by magnitude
    assert metrics._rate_ok(m2, Config())
    assert not metrics._rate_ok(m2 | {"p_max_deg_s": 16.6}, Config())  # > 1.1 × 15
    assert not metrics._rate_ok(m2 | {"p_ref_max_deg_s": 15.0001}, Config())


def test_scenario2_rate_tracking_thresholds() -> None:
    n = 1000
    p_ref = np.full(n, 10.0 * DEG)
    err = np.zeros(n)
    err[:100] = 8.0  # RMS = 8·sqrt(0.1) = 2.53 °/s, max 8 °/s
    tr = _trace(n, phi_dot_ref_rad_s=p_ref, p_rad_s=p_ref - err * DEG)
    sc = scenarios.Scenario(2, "synthetic", n * TS, scenarios._zero, scenarios._zero,
                            scenarios._on, scenarios._on, settled_s=0.5)
    m = metrics.scenario2(tr, sc, Config())
    assert m["rate_rms_error_deg_s"] == pytest.approx(8.0 * math.sqrt(0.1))
    assert m["rate_max_abs_error_deg_s"] == pytest.approx(8.0)
    assert not metrics.accepted(2, m, Config())  # 8 > 50 % of 15
    assert metrics.accepted(2, m | {"rate_max_abs_error_deg_s": 7.5}, Config())
    assert not metrics.accepted(2, m | {"rate_max_abs_error_deg_s": 7.5,
                                        "rate_rms_error_deg_s": 3.01}, Config())


def test_scenario3_peak_includes_the_switch_on_and_torsion_change() -> None:
    """Controller on at 6 s: a 12° flap kick at 6.1 s, then 4° steady; the steady-window
    maximum (10–14 s) says 4°, the whole-on-phase peak says 12°. Torsion std 2 → 3: +50 %."""
    n = 14000
    t = np.arange(n) * TS
    outer = np.where(t >= 6.0, 4.0 * np.sin(2 * np.pi * 8.5 * t), 0.0)
    outer[6100] = 12.0
    inner = np.where(t >= 6.0, 0.1, 0.0)
    inner[6050] = -1.5
    gust = np.sin(2 * np.pi * 8.5 * t)
    mx = np.where(t >= 6.0, 1.0, 4.0) * gust
    torsion = np.where(t >= 6.0, 3.0, 2.0) * np.sign(gust + 1e-12)
    tr = _trace(n, flap3_cmd_rad=outer * DEG, flap1_cmd_rad=inner * DEG, mx_wt_nm=mx,
                m_wr_x_nm=mx, m_wr_y_nm=torsion)
    tr.gust_m_s[:] = 0.5 * gust
    sc = scenarios.harmonic_gust(0.5)
    m = metrics.scenario3(tr, sc, Config())
    assert m["gla_flap_max_deg"] == pytest.approx(4.0, rel=1e-3)
    assert m["gla_flap_peak_deg"] == pytest.approx(12.0)
    assert m["gla_switch_on_overshoot"] == pytest.approx(12.0 / 4.0 - 1.0, rel=1e-3)
    assert m["inner_flap_gla_peak_deg"] == pytest.approx(1.5)
    assert m["torsion_rms_change"] == pytest.approx(0.5, rel=1e-3)
    assert m["gla_rms_reduction"] == pytest.approx(0.75, rel=1e-3)
    assert not metrics.accepted(3, m, Config())  # the 12° kick fails the 8° bound


def test_scenario3_rms_over_whole_gust_periods() -> None:
    """A 1.6 Hz gust: the 4 s windows hold 6.4 periods, whose std about the window mean is
    off by a phase-dependent fraction; the moment's amplitude 4 → 1 is a reduction of 0.75
    exactly once each window is cut to 6 periods (3.75 s = 3750 samples)."""
    n = 14000
    t = np.arange(n) * TS
    mx = 0.3 + np.where(t >= 6.0, 1.0, 4.0) * np.sin(2 * np.pi * 1.6 * t + 0.4)
    tr = _trace(n, flap3_cmd_rad=mx * 0.01, mx_wt_nm=mx, m_wr_x_nm=mx, m_wr_y_nm=mx)
    m = metrics.scenario3(tr, scenarios.harmonic_gust(0.5, 1.6), Config())
    assert m["gla_rms_reduction"] == pytest.approx(0.75, abs=1e-9)
    assert m["m_wr_x_rms_reduction"] == pytest.approx(0.75, abs=1e-9)
    assert m["torsion_rms_change"] == pytest.approx(-0.75, abs=1e-9)
    assert m["rms_window_on_s"] == pytest.approx([10.0, 13.75])
    assert m["window_on_s"] == [10.0, 14.0]  # the flap figures keep the whole window
    # at 8.5 Hz the windows are 34 whole periods: nothing is cut
    m = metrics.scenario3(tr, scenarios.harmonic_gust(0.5), Config())
    assert m["rms_window_off_s"] == pytest.approx([2.0, 6.0])
    assert m["rms_window_on_s"] == pytest.approx([10.0, 14.0])


def test_scenario3_a_transient_decaying_into_the_window_is_seen_against_its_settled_end() -> None:
    """Flap amplitude 5° at 10 s decaying linearly to 4° at 12 s, then 4°: the window's maximum
    holds the transient (overshoot 0 against it), its last 2 s say 4° (+25 %)."""
    n = 14000
    t = np.arange(n) * TS
    amp = np.where(t < 10.0, 5.0, np.clip(5.0 - (t - 10.0) / 2.0, 4.0, 5.0))
    outer = np.where(t >= 6.0, amp * np.cos(2 * np.pi * 8.5 * t), 0.0)
    gust = np.sin(2 * np.pi * 8.5 * t)
    tr = _trace(n, flap3_cmd_rad=outer * DEG, mx_wt_nm=gust, m_wr_x_nm=gust, m_wr_y_nm=gust)
    m = metrics.scenario3(tr, scenarios.harmonic_gust(0.5), Config())
    assert m["gla_switch_on_overshoot"] == pytest.approx(0.0, abs=1e-3)
    assert m["gla_switch_on_overshoot_settled"] == pytest.approx(5.0 / 4.0 - 1.0, rel=1e-3)


def test_scenario4_jump_and_peak_by_hand() -> None:
    """Engaged at 20 s: flap 2 goes 0 → 0.3° at the first engaged step, a 0.7° step at
    20.1 s, a 4.5° peak at 21.5 s; a 9° excursion at 22.5 s is outside both windows."""
    sc = scenarios.engagement(0.5)
    n = round(sc.duration_s / TS)
    t = np.arange(n) * TS
    flap2 = np.zeros(n)
    k = round(20.0 / TS)
    flap2[k:] = 0.3
    flap2[k + 100:] = 1.0
    flap2[k + 1500] = -4.5
    flap2[k + 2500] = 9.0
    tr = _trace(n, flap2_cmd_rad=flap2 * DEG, phi_rad=np.where(t >= 20, 0.1, 0.0))
    m = metrics.scenario4(tr, sc, Config())
    assert m["engage_flap_jump_deg"] == pytest.approx(0.7)
    assert m["engage_flap_peak_deg"] == pytest.approx(4.5)
    assert m["disengaged_phi_max_deg"] == 0.0
    assert not metrics.accepted(4, m, Config())  # 0.7 > 0.5
    flap2[k + 100:k + 1500] = 0.3
    m = metrics.scenario4(_trace(n, flap2_cmd_rad=flap2 * DEG), sc, Config())
    assert m["engage_flap_jump_deg"] == pytest.approx(0.3)  # the first step counts
    assert metrics.accepted(4, m, Config())
