"""`sewt analyze`: the linearised whole loop against the SIL of the real blocks, the margins
against each other, the envelope against a loop known to go unstable."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sewt import strict_json
from sewt.codegen.chain import build_definitions
from sewt.codegen.config import Config, ErrorController, InnerLoop, default_config
from sewt.codegen.synthesis import closed_loop as cl
from sewt.codegen.synthesis import loop_analysis as la
from sewt.host.cli import main
from sewt.host.sil import runner
from sewt.host.sil.scenarios import Scenario
from sewt.host.wing import load_wing

DEG = math.pi / 180.0
TS = 0.001


@pytest.fixture(scope="module")
def wing():
    return load_wing()


@pytest.fixture(scope="module")
def lin():
    return cl.linearize_chain(build_definitions(default_config()))


@pytest.fixture(scope="module")
def loop(lin, wing):
    return cl.close(lin, cl.lift_wing(wing, TS))


def _sil(wing, stick, gust, ctrl: float, duration: float):
    sc = Scenario(0, "analysis check", duration, stick, gust, lambda t: ctrl, lambda t: ctrl)
    cfg = default_config()
    return runner.run(cfg, wing, sc, runner.casadi_instances(cfg))


def test_linear_loop_follows_the_sil_stick_response(loop, wing) -> None:
    """Small stick step through the real blocks (CasADi evaluation, PWM latch, DAQ
    quantisation, 3 kHz wing) against the lifted linear loop from the same input
    (measured with the structured default design: 0.08 %, 0.008 %, 0.09 %, 0.49 % of the
    peaks; with the H∞ design 0.09 %, 0.016 %, 0.2 %, 0.28 %)."""
    # the stick after the engagement fades (engagement.stick_fade_s): the linear loop is the
    # faded-in one
    t_on = Config().engagement.stick_fade_s + 0.5
    tr = _sil(wing, lambda t: 3 * DEG if t_on <= t < t_on + 2.0 else 0.0, lambda t: 0.0, 1.0,
              t_on + 3.5)
    w = np.zeros((len(tr.t_s), 6))
    w[:, cl.Loop.W_STICK] = tr.stick_rad_s
    z = cl.simulate(loop, w)
    flaps = np.stack([tr[f"flap{i}_cmd_rad"] for i in range(1, 5)], axis=1)
    # tolerances of a fraction of the peak; the PWM latch taken as no delay at all would
    # miss each of them (0.22 %, 0.021 %, 0.23 %, 1.34 % measured)
    for sil, linear, tol in ((tr["p_rad_s"], z[:, cl.Loop.Z_P], 0.0015),
                             (tr["phi_rad"], z[:, cl.Loop.Z_PHI], 0.00015),
                             (flaps, z[:, cl.Loop.Z_FLAP], 0.0015),
                             (tr["mx_wt_nm"], z[:, cl.Loop.Z_MX], 0.008)):
        assert np.max(np.abs(sil - linear)) <= tol * np.max(np.abs(sil))


def test_gla_sweep_matches_the_sil_at_the_design_frequency(lin, wing) -> None:
    """The 8.5 Hz reduction from the frequency response against RMS ratios of two SIL runs
    (controller on / off) in steady state."""
    def gust(t: float) -> float:
        return 0.3 * math.sin(2 * math.pi * 8.5 * t)

    # steady: after the fades (1 s) and the settling of the default design's resonant GLA
    k = slice(6000, 9000)
    on = _sil(wing, lambda t: 0.0, gust, 1.0, 9.0)["mx_wt_nm"][k]
    off = _sil(wing, lambda t: 0.0, gust, 0.0, 9.0)["mx_wt_nm"][k]
    sil_reduction = 1 - np.std(on) / np.std(off)
    sweep = la.gla_sweep(lin, cl.lift_wing(wing, TS), TS)
    assert sweep["gla_reduction_at_hz"]["8.5"] == pytest.approx(sil_reduction, abs=0.01)


def test_disk_margin_is_consistent_with_the_common_gain_margin(lin, wing) -> None:
    """A simultaneous disk of size α guarantees every common real gain in
    [(2−α)/(2+α), (2+α)/(2−α)]; the bisection on the eigenvalues must find at least that."""
    lw = cl.lift_wing(wing, TS)
    dm = la.disk_margins(lin, lw, TS, la.margin_grid(TS, 150))
    cg = la.common_gain_margin(lin, lw)
    alpha = dm["disk_margin_simultaneous_alpha"]
    lo, hi = cg["common_gain_range"]
    assert lo <= (2 - alpha) / (2 + alpha) * 1.002
    assert hi >= (2 + alpha) / (2 - alpha) / 1.002
    assert dm["disk_margin_simultaneous_db"] <= dm["disk_margin_loop_at_a_time_db"]
    # and the gain limit is a real stability boundary of the loop
    assert cl.close(lin, lw, flap_gain=hi * 0.99).spectral_radius() < 1.0
    assert cl.close(lin, lw, flap_gain=hi * 1.01).spectral_radius() > 1.0


def test_envelope_finds_the_unstable_corner_of_a_fast_outer_loop(wing) -> None:
    """Outer-loop poles at (s + 4)³ leave too little margin (measured with the structured
    default: 2 of these 4 points unstable; (s + 2)³ is stable on all of them): the envelope
    must flag points (and list their parameters); the grid is the full product of its axes."""
    cfg = Config(error_controller=ErrorController(k_rate_1_s=12.0, k_angle_1_s2=48.0,
                                                  k_int_1_s3=64.0))
    lin = cl.linearize_chain(build_definitions(cfg))
    env = la.Envelope(airspeed_m_s=(30.0, 40.0), flap_effectiveness=(1.0, 2.0),
                      bending_frequency_factor=(1.0,), damping_factor=(1.0,), delay_s=(0.002,))
    res = la.envelope(lin, wing, TS, env)
    assert res["envelope_points"] == 4
    assert res["envelope_unstable_points"] >= 1
    worst = res["envelope_unstable"][0]
    assert set(worst) >= {"airspeed_m_s", "flap_effectiveness", "bending_frequency_factor",
                          "damping_factor", "delay_s", "spectral_radius"}
    assert worst["spectral_radius"] >= 1.0


def test_trim_point_is_at_rest(lin) -> None:
    """Linearised where the controller is engaged and at rest (nothing drifts there): every
    state zero but the engagement fades, which have reached 1 (docs/control_law.md)."""
    assert np.all(np.isfinite(lin.a)) and lin.a.shape[0] == len(lin.x_trim)
    names = [s.name for s in build_definitions(default_config()).model.states]
    fades = np.array(["fade" in n for n in names])
    assert fades.any() and np.all(lin.x_trim[fades] == 1.0)
    assert np.max(np.abs(lin.x_trim[~fades])) == 0.0


def test_analyze_json_has_the_contract_keys(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["analyze", "--json"])
    res = strict_json.loads(capsys.readouterr().out)  # refuses Infinity/NaN
    for key in ("disk_margin_simultaneous_db", "disk_margin_loop_at_a_time_db",
                "common_gain_margin_db", "spectral_radius", "envelope_points",
                "envelope_unstable_points", "envelope_unstable", "gla_amplification_max",
                "gla_reduction_at_hz", "torsion_change_design_hz", "accepted",
                "torsion_gla_flap_bound_deg", "torsion_target_feasible", "gla_off_nominal",
                "gla_reduction_off_nominal_min", "gla_amplification_off_nominal_max",
                "torsion_change_least_at_gla_reduction", "gla_reduction_most_at_torsion_cap",
                "torsion_peak_change", "torsion_peak_closed_at_hz"):
        assert key in res
    # the shipped wing: no controller meets the torsion and reduction goals within 8°
    assert res["torsion_gla_flap_bound_deg"] > res["gla_flap_limit_deg"] == 8.0
    assert res["torsion_target_feasible"] is False and res["checks"]["torsion"] is False
    assert res["envelope_points"] == 5 * 6 * 3 * 3 * 4
    assert code == (0 if res["accepted"] else 1)


def test_gla_off_nominal_is_the_sweep_of_each_variant_wing(lin, wing) -> None:
    """The off-nominal GLA report: one row per wing of GLA_OFF_NOMINAL, each the GLA sweep
    of that wing rebuilt from the parameter file (recomputed here for the stiffer wing)."""
    res = la.gla_off_nominal(lin, wing, TS)
    rows = {r["wing"]: r for r in res["gla_off_nominal"]}
    assert list(rows) == [name for name, _, _ in la.GLA_OFF_NOMINAL]
    stiffer = la._wing_variant(wing, wing.params.flow.velocity_m_s, 1.2, 1.0)
    stiff = la.gla_sweep(lin, cl.lift_wing(stiffer, TS), TS)
    assert rows["bending x1.2"]["gla_reduction_design_hz"] == stiff["gla_reduction_design_hz"]
    assert res["gla_reduction_off_nominal_min"] == min(
        r["gla_reduction_design_hz"] for r in rows.values())
    nominal = la.gla_sweep(lin, cl.lift_wing(wing, TS), TS)["gla_reduction_design_hz"]
    assert rows["bending x1.2"]["gla_reduction_design_hz"] != nominal  # the wing did change


def test_free_allocation_trial_design_improves_the_whole_loop(wing) -> None:
    """The shipped trial design (codegen/designs/free_hinf_inner_loop.json) against the
    default, as stated in docs/synthesis.md: larger simultaneous disk margin, smaller gust
    amplification, allocation from the weights (tracking ≈ 2 : 1 without a matrix)."""
    figures = {}
    for name in ("robust", "free_hinf"):
        lin = cl.linearize_chain(build_definitions(Config(inner_loop=InnerLoop(design_file=name))))
        lw = cl.lift_wing(wing, TS)
        figures[name] = la.disk_margins(lin, lw, TS, la.margin_grid(TS, 150)) | la.gla_sweep(
            lin, lw, TS)
    old, new = figures["robust"], figures["free_hinf"]
    assert new["disk_margin_simultaneous_db"] > old["disk_margin_simultaneous_db"] + 1.5
    assert new["gla_amplification_max"] < old["gla_amplification_max"] - 1.0
    assert new["gla_reduction_design_hz"] >= 0.66
