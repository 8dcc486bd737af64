"""Whole-loop tuning (codegen/synthesis/loop_tuning.py): the structured modifications by
hand, the error-controller gains carried by the design, and the shipped default against the
H∞ design it was tuned from, with the outer loop closed (`sewt analyze`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sewt.codegen.blocks.error_controller import DEFAULT_GAINS, error_gains
from sewt.codegen.chain import build_definitions
from sewt.codegen.config import Config, ErrorController, InnerLoop, default_config
from sewt.codegen.design_file import load_design
from sewt.codegen.synthesis import closed_loop as cl
from sewt.codegen.synthesis import loop_analysis as la
from sewt.codegen.synthesis import loop_tuning as lt
from sewt.codegen.synthesis.lti import SS
from sewt.host.cli import main
from sewt.host.wing import load_wing

TS = 0.001


def _resp(d, f_hz: float) -> np.ndarray:
    k = SS(d.a, d.b, d.c, d.d, TS)
    z = np.exp(1j * 2 * math.pi * f_hz * TS)
    return k.c @ np.linalg.solve(z * np.eye(k.n) - k.a, k.b) + k.d


def test_apply_shapes_the_inputs_and_rolls_off_the_outputs_as_stated() -> None:
    base = load_design("robust", TS)
    prm = lt.LoopParams(outer_pole_1_s=0.2, mx_dc_scale=0.25, mx_corner_hz=3.0,
                        gla_scale=0.5, rolloff_hz=120.0, gla_band_zeta=0.3)
    new = lt.apply(base, prm)
    assert new.order == base.order + 1 + 2 * 4 + 2 * 4  # M_x filter, 4 band-passes, 4 roll-offs
    # M_x column: ×c at (near) DC, ×1 well above the corner (less the roll-off)
    lo_b, lo_n = _resp(base, 0.001)[:, 1], _resp(new, 0.001)[:, 1]
    assert np.allclose(lo_n, 0.25 * lo_b, rtol=1e-3)
    roll = lambda f: 1 / (1 - (f / 120) ** 2 + 2j * 0.7 * f / 120)  # noqa: E731
    hi_b, hi_n = _resp(base, 60.0)[:, 1], _resp(new, 60.0)[:, 1]
    shaped = (1j * 60 + 0.25 * 3.0) / (1j * 60 + 3.0) * roll(60.0)
    assert np.allclose(hi_n, shaped * hi_b, rtol=0.02)
    # accelerations: gain × band-pass, unit at 8.5 Hz; r untouched but for the roll-off
    f = la.GLA_DESIGN_HZ
    assert np.allclose(_resp(new, f)[:, 2:], 0.5 * roll(f) * _resp(base, f)[:, 2:], rtol=0.02)
    assert np.allclose(_resp(new, 0.5)[:, 0], roll(0.5) * _resp(base, 0.5)[:, 0], rtol=1e-3)
    assert abs(_resp(new, 0.5)[0, 2]) < 0.2 * 0.5 * abs(_resp(base, 0.5)[0, 2])
    assert new.metadata["loop_tuning"]["error_controller"] == pytest.approx(
        {"k_rate_1_s": 0.6, "k_angle_1_s2": 0.12, "k_int_1_s3": 0.008})


def test_error_gains_come_from_the_design_unless_configured() -> None:
    tuned = load_design("tuned", TS)
    want = tuned.metadata["loop_tuning"]["error_controller"]
    assert error_gains(Config(), tuned) == want
    assert error_gains(Config(), load_design("robust", TS)) == DEFAULT_GAINS
    cfg = Config(error_controller=ErrorController(k_rate_1_s=2.0))
    assert error_gains(cfg, tuned)["k_rate_1_s"] == 2.0
    assert error_gains(cfg, tuned)["k_int_1_s3"] == want["k_int_1_s3"]
    tuned_cfg = Config(inner_loop=InnerLoop(design_file="tuned"))
    params = {p.name: p.value for p in build_definitions(tuned_cfg).model.params}
    assert params["k_rate_1_s"] == want["k_rate_1_s"]


def test_design_from_needs_tune_loop(capsys: pytest.CaptureFixture[str], tmp_path) -> None:
    out = tmp_path / "x.json"
    assert main(["design", "--from", "robust", "--out", str(out)]) == 2
    assert not out.exists()
    assert "--tune-loop" in capsys.readouterr().err


@pytest.mark.slow
def test_tuned_design_beats_its_hinf_base_on_the_whole_loop() -> None:
    """docs/synthesis.md's table: the tuned design (H∞ + whole-loop tuning) against the H∞
    design it was tuned from, on the full envelope grid, the outer loop closed."""
    wing = load_wing()
    res = {}
    for name in ("robust", "tuned"):
        defs = build_definitions(Config(inner_loop=InnerLoop(design_file=name)))
        res[name] = la.analyze(defs, wing)
    old, new = res["robust"], res["tuned"]
    assert new["envelope_points"] == old["envelope_points"] == 1080
    # measured: 249 / 411 unstable, ±5.2 / ±2.9 dB, 2.14 / 3.00, 0.711 / 0.721, +72 / +71 %
    assert new["envelope_unstable_points"] < old["envelope_unstable_points"] - 100
    assert new["disk_margin_simultaneous_db"] > old["disk_margin_simultaneous_db"] + 2.0
    assert new["gla_amplification_max"] < old["gla_amplification_max"] - 0.8
    assert new["gla_reduction_design_hz"] >= 0.66
    assert new["torsion_change_design_hz"] <= old["torsion_change_design_hz"] + 0.02
    assert new["common_gain_margin_db"] > old["common_gain_margin_db"]
    assert not new["accepted"]  # issue 11's targets are not all met (docs/synthesis.md)


def test_linearisation_trim_guess_is_used_only_at_rest() -> None:
    defs = build_definitions(default_config())
    lin = cl.linearize_chain(defs)
    again = cl.linearize_chain(defs, x_guess=lin.x_trim)
    assert np.array_equal(again.a, lin.a) and np.array_equal(again.x_trim, lin.x_trim)
    wrong = cl.linearize_chain(defs, x_guess=lin.x_trim + 1.0)  # not at rest: settled again
    assert np.array_equal(wrong.x_trim, lin.x_trim)


def test_torsion_target_conflicts_with_the_gla_flap_limits() -> None:
    """docs/synthesis.md: at 8.5 Hz no controller reduces M_x by 66 % with torsion ≤ +20 %
    within the 8° GLA flap limit; with the outer flaps alone it needs far more than the
    flap limit, and without the torsion target the outer flaps need ≈ 4.2°."""
    wing = load_wing()
    assert la.gla_flap_bound(wing, 0.66, 1.2) > 8.0
    assert la.gla_flap_bound(wing, 0.66, 1.2, flaps=(2, 3)) > 15.0
    assert 3.5 < la.gla_flap_bound(wing, 0.66, 100.0, flaps=(2, 3)) < 5.0
    # linear in the gust: half the gust, half the flaps (the same optimum, found again)
    full, half = la.gla_flap_bound(wing, 0.66, 1.2), la.gla_flap_bound(wing, 0.66, 1.2, 0.25)
    assert abs(half / full - 0.5) < 1e-4


def test_the_torsion_trade_is_the_edge_of_the_flap_limit() -> None:
    """The two ends of the trade `sewt analyze` reports sit on the 8° bound: the least torsion
    rise with 66 % reduction fits, 1 % less does not; likewise the largest reduction with
    +20 % torsion. Both beyond the goals (the goals together are infeasible)."""
    wing = load_wing()
    g = wing.gust_amplitude_m_s
    trade = la.gla_torsion_trade(wing, 0.66, 1.2, 8.0)
    least, most = (trade["torsion_change_least_at_gla_reduction"],
                   trade["gla_reduction_most_at_torsion_cap"])
    assert least > 0.2 and most < 0.66
    assert la.gla_flap_bound(wing, 0.66, 1 + least, g) <= 8.0 < la.gla_flap_bound(
        wing, 0.66, 1 + least - 0.01, g)
    assert la.gla_flap_bound(wing, most, 1.2, g) <= 8.0 < la.gla_flap_bound(
        wing, most + 0.01, 1.2, g)
