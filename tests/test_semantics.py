"""Semantic checks of the generated C against independent references (with tolerances)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import control
import numpy as np
import pytest

from sewt.codegen.blocks.error_controller import error_gains, ideal_reference
from sewt.codegen.config import DEG, Config
from sewt.codegen.design_file import load_design

TS = 0.001


def _columns(inst, n: int, **columns: float) -> np.ndarray:
    return np.column_stack([np.full(n, columns.get(name, 0.0)) for name in inst.inputs])


def _run(inst, columns: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    n = len(next(iter(columns.values())))
    u = np.column_stack([np.broadcast_to(columns.get(name, 0.0), n) for name in inst.inputs])
    y = inst.run(u)
    return {name: y[:, i] for i, name in enumerate(inst.outputs)}


def test_reference_model_matches_python_control_while_unsaturated(default_lib) -> None:
    """Below the stick limit the saturated command filter is the paper's linear model."""
    inst = default_lib.instance("reference_model")
    w0, zeta = 2.0, 0.8
    sys_c = control.ss(
        [[0, 1], [-w0**2, -2 * zeta * w0]], [[0, 0], [w0**2, 2 * zeta * w0]],
        np.eye(2), np.zeros((2, 2)),
    )
    t = np.arange(0, 12, TS)
    rate_cmd = np.where((t > 0.5) & (t < 6), 5 * DEG, 0.0)  # peak p_ref 5.9 °/s < 15 °/s
    angle_cmd = np.cumsum(rate_cmd) * TS
    out = _run(inst, {"phi_cmd_rad": angle_cmd, "phi_dot_cmd_rad_s": rate_cmd,
                      "ctrl_enable": 1.0})
    ref = control.forced_response(sys_c, t, np.vstack([angle_cmd, rate_cmd]))
    # Outputs are the state at the start of each step.
    np.testing.assert_allclose(out["phi_ref_rad"], ref.outputs[0], atol=2e-3 * angle_cmd.max())
    np.testing.assert_allclose(out["phi_dot_ref_rad_s"], ref.outputs[1], atol=3e-3 * 5 * DEG)
    # Rate feed-forward: a pure rate command is followed with no steady lag in rate.
    assert out["phi_dot_ref_rad_s"][5900] == pytest.approx(5 * DEG, rel=1e-3)


def _reference(default_lib, rate_deg_s: np.ndarray) -> dict[str, np.ndarray]:
    inst = default_lib.instance("reference_model")
    rate = rate_deg_s * DEG
    return _run(inst, {"phi_cmd_rad": np.cumsum(rate) * TS, "phi_dot_cmd_rad_s": rate,
                       "ctrl_enable": 1.0})


@pytest.mark.parametrize("profile", ["step", "reversal", "fast_reversal", "beyond_limit"])
def test_reference_rate_never_exceeds_the_stick_limit(default_lib, profile) -> None:
    t = np.arange(0, 10, TS)
    rate = {
        "step": np.where(t > 0.5, 15.0, 0.0),
        "reversal": np.where(t < 4, -15.0, 15.0),
        "fast_reversal": np.where(np.floor(t / 0.4) % 2 == 0, 15.0, -15.0),
        "beyond_limit": np.where(t > 0.5, 15.0, 0.0),  # Φ_cmd far ahead of Φ_ref
    }[profile]
    if profile == "beyond_limit":
        out = _run(default_lib.instance("reference_model"),
                   {"phi_cmd_rad": np.full(len(t), 1.0), "phi_dot_cmd_rad_s": rate * DEG,
                    "ctrl_enable": 1.0})
    else:
        out = _reference(default_lib, rate)
    p_ref = out["phi_dot_ref_rad_s"]
    assert np.abs(p_ref).max() <= 15 * DEG  # bit-level bound, no tolerance
    # consistent: the angle reference is the integral of the rate reference
    assert np.allclose(np.diff(out["phi_ref_rad"]), TS * p_ref[1:], rtol=0, atol=1e-15)
    accel_limit = Config().reference.accel_limit_deg_s2 * DEG
    assert np.abs(out["phi_ddot_ref_rad_s2"]).max() <= accel_limit


def test_reference_full_stick_is_a_smoothed_stick(default_lib) -> None:
    """Full stick: p_ref rises monotonically to 15 °/s, no overshoot. First at the
    acceleration limit a (30 °/s²), then, from p_1 = 15 − a/(2ζω0), along the lag
    1/(2ζω0): p_ref = 15 − (15 − p_1) e^(−2ζω0 (t − t_1)), t_1 = p_1 / a."""
    t = np.arange(0, 4, TS)
    p_ref = _reference(default_lib, np.full(len(t), 15.0))["phi_dot_ref_rad_s"] / DEG
    assert np.all(np.diff(p_ref) >= 0.0)
    a, k = Config().reference.accel_limit_deg_s2, 2 * 0.8 * 2.0
    assert p_ref[100] == pytest.approx(0.1 * a, rel=1e-9)  # on the acceleration limit
    p1 = 15.0 - a / k
    t1 = p1 / a
    at = t1 + 1 / k
    assert p_ref[round(at / TS)] == pytest.approx(15 - (15 - p1) * math.exp(-1), rel=2e-3)
    assert p_ref[-1] == pytest.approx(15.0, rel=1e-4)


def test_reference_tracks_the_aircraft_while_not_engaged(default_lib) -> None:
    inst = default_lib.instance("reference_model")
    n = 500
    phi, p = np.linspace(0.1, 0.3, n), np.full(n, 0.05)
    out = _run(inst, {"phi_cmd_rad": np.full(n, 1.0), "phi_dot_cmd_rad_s": np.full(n, 0.2),
                      "phi_rad": phi, "p_rad_s": p, "ctrl_enable": 0.0})
    assert np.array_equal(out["phi_ref_rad"][1:], phi[:-1])  # reference = actual
    assert np.array_equal(out["phi_dot_ref_rad_s"][1:], p[:-1])
    assert np.all(out["phi_ddot_ref_rad_s2"] == 0.0)
    fast = _run(inst, {"p_rad_s": np.full(3, 1.0), "ctrl_enable": 0.0})
    assert fast["phi_dot_ref_rad_s"][-1] == 15 * DEG  # tracking stays inside the limit


def _pilot(default_lib, stick_deg_s: float, phi_deg: float, steps: int, x0: float = 0.0,
           engaged: float = 1.0):
    inst = default_lib.instance("pilot_command")
    inst.set_state([x0 * DEG, 1.0])  # stick authority fully faded in
    out = _run(inst, {"stick_roll_rate_rad_s": np.full(steps, stick_deg_s * DEG),
                      "phi_rad": np.full(steps, phi_deg * DEG), "ctrl_enable": engaged})
    return {k: v / DEG if k != "attitude_weight" else v for k, v in out.items()}


@pytest.mark.parametrize("sign", [1, -1])
def test_pilot_rcah_within_35_deg(default_lib, sign) -> None:
    out = _pilot(default_lib, sign * 10.0, sign * 20.0, 2000, x0=sign * 20.0)
    assert np.all(out["attitude_weight"] == 0.0)
    assert out["phi_dot_cmd_rad_s"][-1] == pytest.approx(sign * 10.0)
    # Commanded angle integrates the rate: 20° + 10°/s * 1.999 s.
    assert out["phi_cmd_rad"][-1] == pytest.approx(sign * (20 + 10 * 1.999), abs=1e-9)


def test_pilot_rate_limit_15_deg_s(default_lib) -> None:
    out = _pilot(default_lib, 40.0, 0.0, 100)
    assert out["phi_dot_cmd_rad_s"].max() == pytest.approx(15.0)
    out = _pilot(default_lib, -40.0, 0.0, 100)
    assert out["phi_dot_cmd_rad_s"].min() == pytest.approx(-15.0)


@pytest.mark.parametrize("sign", [1, -1])
def test_pilot_attitude_mode_beyond_35_deg(default_lib, sign) -> None:
    full = _pilot(default_lib, sign * 15.0, sign * 50.0, 2000, x0=sign * 40.0)
    assert np.all(full["attitude_weight"] == 1.0)
    assert np.all(full["phi_dot_cmd_rad_s"] == 0.0)
    assert np.all(full["phi_cmd_rad"] == pytest.approx(sign * 60.0))  # full stick: 60°
    released = _pilot(default_lib, 0.0, sign * 50.0, 2000, x0=sign * 60.0)
    assert np.all(released["phi_cmd_rad"] == pytest.approx(sign * 35.0))  # back to 35°


def test_pilot_hard_limit_60_deg_and_smooth_blend(default_lib) -> None:
    out = _pilot(default_lib, 15.0, 0.0, 10000)  # RCAH integrates 15°/s for 10 s
    assert out["phi_cmd_rad"].max() == pytest.approx(60.0)
    assert np.all(out["phi_cmd_rad"] <= 60.0 + 1e-12)
    mid = _pilot(default_lib, 15.0, 36.0, 1, x0=36.0)  # halfway into the 2° blend band
    assert mid["attitude_weight"][0] == pytest.approx(0.5)
    assert mid["phi_dot_cmd_rad_s"][0] == pytest.approx(7.5)
    assert mid["phi_cmd_rad"][0] == pytest.approx(0.5 * 36.0 + 0.5 * 60.0)


def test_pilot_integrator_follows_the_aircraft_outside_rcah_and_when_not_engaged(
        default_lib) -> None:
    inst = default_lib.instance("pilot_command")
    attitude = _pilot(default_lib, -15.0, 50.0, 3, x0=20.0)  # w = 1: Φ_int ← Φ
    assert attitude["phi_cmd_rad"][0] == pytest.approx(35.0 - 25.0)  # full left: 10°
    inst.set_state([20 * DEG, 1.0])
    _run(inst, {"stick_roll_rate_rad_s": np.full(2, 0.2), "phi_rad": np.full(2, 50 * DEG),
                "ctrl_enable": 1.0})
    assert inst.get_state()[0] == pytest.approx(50 * DEG)
    inst.set_state([20 * DEG, 1.0])
    off = _run(inst, {"stick_roll_rate_rad_s": np.full(3, 0.2), "phi_rad": np.full(3, 0.1),
                      "ctrl_enable": 0.0})
    assert inst.get_state()[0] == 0.1 and inst.get_state()[1] == 0.0  # Φ_int = Φ, no fade
    assert np.all(off["phi_dot_cmd_rad_s"][1:] == 0.0)  # stick authority zero


def test_pilot_stick_fades_in_after_engagement(default_lib) -> None:
    inst = default_lib.instance("pilot_command")
    fade_s = Config().engagement.stick_fade_s
    n = round(fade_s / TS) + 10
    out = _run(inst, {"stick_roll_rate_rad_s": np.full(n, 15 * DEG), "ctrl_enable": 1.0})
    rate = out["phi_dot_cmd_rad_s"] / DEG
    assert rate[0] == 0.0 and np.all(np.diff(rate) >= 0.0)
    half = round(fade_s / 2 / TS)
    assert rate[half] == pytest.approx(7.5, rel=1e-9)  # smoothstep(½) = ½
    assert rate[-1] == pytest.approx(15.0)


def test_roll_sim_eq5_and_integration(default_lib) -> None:
    inst = default_lib.instance("roll_sim")
    names = inst.params
    p = inst.get_params()
    for name, value in {"jxx_kgm2": 1e7, "jzz_kgm2": 2e7, "jzx_kgm2": 1e6,
                        "roll_damping_nms_rad": -1e6, "m_other_nm": 0.0}.items():
        p[names.index(name)] = value
    inst.set_params(p)
    inst.set_state([0.0, 0.1])  # Φ = 0, p = 0.1 rad/s
    y = inst.step([1e6, 5e5, 1.0])
    # Eq. 5 by hand: M_x = 1e6 - 1e6*0.1 = 9e5; (2e7*9e5 + 1e6*5e5) / (1e7*2e7 - 1e12)
    assert y[2] == pytest.approx(18.5 / 199.0, rel=1e-12)
    assert (y[0], y[1]) == (0.0, 0.1)
    phi, rate = inst.get_state()
    assert rate == pytest.approx(0.1 + TS * 18.5 / 199.0, rel=1e-12)
    assert phi == pytest.approx(TS * rate, rel=1e-12)  # semi-implicit Euler


def test_roll_sim_is_parked_while_not_engaged(default_lib) -> None:
    inst = default_lib.instance("roll_sim")
    y = _run(inst, {"mx_ac_nm": np.full(1000, 1e6), "ctrl_enable": 0.0})
    assert np.all(y["phi_rad"] == 0.0) and np.all(y["p_rad_s"] == 0.0)
    assert np.all(y["pdot_rad_s2"] == 0.0)
    flying = _run(inst, {"mx_ac_nm": np.full(3, 1e6), "ctrl_enable": 1.0})
    assert flying["p_rad_s"][-1] > 0.0


def test_control_interface_eq8(default_lib) -> None:
    y = default_lib.instance("control_interface").step([0.84])
    assert y[0] == pytest.approx(0.5 * 1.2288 * 25.0 * 0.84, rel=1e-12)  # 12.9024 N·m


def test_sim_interface_scales_both_wings(default_lib) -> None:
    y = default_lib.instance("sim_interface").step([10.0])
    assert y[0] == pytest.approx(2 * 25.0**4 * 10.0)


def test_daq_and_pwm_maps(default_lib) -> None:
    daq = default_lib.instance("daq_map").step([1000, -2, 0, 32767, -32768])
    assert list(daq) == pytest.approx([5.0, -0.01, 0.0, 163.835, -163.84])
    pwm = default_lib.instance("pwm_map")
    pulses = pwm.step([0.1, 0.0, -10.0, 10.0])
    assert pulses[0] == math.floor(760000 + 509295.8 * 0.1 + 0.5) == 810930
    assert pulses[1] == 760000
    assert (pulses[2], pulses[3]) == (400000, 1120000)  # clamped to the servo range


def test_error_controller_paths_share_one_integrator(default_lib) -> None:
    inst = default_lib.instance("error_controller")
    cfg = Config()
    g = SimpleNamespace(**error_gains(cfg, load_design(cfg.inner_loop.design_file,
                                                       cfg.timing.ts_s)),
                        integrator_limit_rad_s2=cfg.error_controller.integrator_limit_rad_s2)
    on = {"ctrl_enable": 1.0}
    # Constant angle error: z grows by Ts * k_int * e each step.
    y = _run(inst, {"phi_rad": np.full(3, -0.1)} | on)
    assert y["correction_rad_s2"] == pytest.approx([1, 2, 3] * np.array(TS * g.k_int_1_s3 * 0.1))
    inst.reset()
    # A rate-error step: the D path adds k_rate * Δe once, the P path Ts * k_angle * e per step.
    y = _run(inst, {"p_rad_s": np.full(2, -0.2)} | on)
    assert y["correction_rad_s2"][0] == pytest.approx(
        g.k_rate_1_s * 0.2 + TS * g.k_angle_1_s2 * 0.2)
    assert y["correction_rad_s2"][1] - y["correction_rad_s2"][0] == pytest.approx(
        TS * g.k_angle_1_s2 * 0.2)
    inst.reset()
    y = _run(inst, {"phi_rad": np.full(100000, -10.0), "ctrl_enable": 1.0})
    assert y["correction_rad_s2"].max() == pytest.approx(g.integrator_limit_rad_s2)  # clamp


def test_error_controller_compares_against_w_ref_of_the_reference(default_lib) -> None:
    """A reference-angle step: Φ_id follows it through W_ref (the default design's: 40
    rad/s, ζ 0.7), as python-control's step response of ω²/(s² + 2ζωs + ω²); p_id is its
    rate."""
    inst = default_lib.instance("error_controller")
    cfg = Config()
    w, z = ideal_reference(cfg, load_design(cfg.inner_loop.design_file, cfg.timing.ts_s))
    n = 400
    _, x = inst.run_with_states(_columns(inst, n, phi_ref_rad=0.2, phi_rad=0.2, ctrl_enable=1.0))
    t = np.arange(0, n + 2) * TS
    ref = control.step_response(control.tf([w * w], [1, 2 * z * w, w * w]), t).outputs
    # x[k] is the state after step k + 1; semi-implicit Euler leads the continuous filter by
    # about one more step (measured ≈ 0.5 % of the step at 35 rad/s, 0.12 % at 10)
    np.testing.assert_allclose(x[:, 2], 0.2 * ref[2:], atol=1e-2 * 0.2)
    np.testing.assert_allclose(x[1:, 3], np.diff(x[:, 2]) / TS, rtol=1e-6, atol=1e-9)
    # an aircraft that follows the ideal response exactly gets no correction at all
    start = np.vstack([np.zeros((1, x.shape[1])), x[:-1]])  # the state at each step's start
    inst.reset()
    w = _run(inst, {"phi_ref_rad": np.full(n, 0.2), "phi_rad": start[:, 2],
                    "p_rad_s": start[:, 3], "ctrl_enable": 1.0})
    assert np.all(w["correction_rad_s2"] == 0.0)


def test_error_controller_holds_zero_correction_while_not_engaged(default_lib) -> None:
    """PITFALLS: gating only the output let the integrator wind up to its clamp."""
    inst = default_lib.instance("error_controller")
    n = 20000
    y = _run(inst, {"phi_ref_rad": np.full(n, 0.5), "phi_dot_ref_rad_s": np.full(n, 0.1),
                    "phi_rad": np.full(n, -0.3), "p_rad_s": np.full(n, 0.4),
                    "ctrl_enable": 0.0})
    assert np.all(y["correction_rad_s2"] == 0.0)
    z, e_prev, phi_id, p_id = inst.get_state()
    assert (z, phi_id, p_id) == (0.0, 0.5, 0.1)  # ideal reference = reference
    assert e_prev == pytest.approx(0.1 - 0.4)


def _full_fade(inst, gla: float = 1.0) -> None:
    x = inst.get_state()
    x[-2:] = 1.0, gla  # ctrl_fade, gla_fade: engaged long ago
    inst.set_state(x)


def test_inner_loop_limits_enable_and_gla_switch(default_lib) -> None:
    inst = default_lib.instance("inner_loop")
    n = 2000
    big = _run(inst, {"mx_cmd_wt_nm": np.full(n, -500.0), "ctrl_enable": np.ones(n)})
    flaps = np.column_stack([big[f"flap{i}_cmd_rad"] for i in range(1, 5)])
    assert np.abs(flaps).max() == pytest.approx(15 * DEG)
    slew = Config().inner_loop.flap_rate_limit_deg_s * DEG * TS
    assert np.abs(np.diff(flaps, axis=0)).max() <= slew * (1 + 1e-12)
    off = _run(inst, {"mx_cmd_wt_nm": np.full(n, -500.0), "ctrl_enable": np.zeros(n)})
    assert np.abs(off["flap1_cmd_rad"][-1]) == 0.0  # disabled: back to neutral
    assert np.all(inst.get_state() == 0.0)  # state held at zero, fades reset
    acc = np.sin(2 * np.pi * 8.5 * np.arange(n) * TS) * 20.0
    cols = {f"acc{i}_m_s2": acc for i in range(1, 5)} | {"ctrl_enable": np.ones(n)}
    _full_fade(inst, gla=0.0)
    gla_off = _run(inst, cols)
    inst.reset()
    _full_fade(inst)
    gla_on = _run(inst, cols | {"gla_enable": np.ones(n)})
    assert np.all(gla_off["flap3_cmd_rad"] == 0.0)
    assert np.abs(gla_on["flap3_cmd_rad"]).max() > 1e-3
    inst.reset()
    _full_fade(inst)
    # GLA switched off while on: fades out over gla_fade_out_s, not the slower fade-in
    out = round(Config().engagement.gla_fade_out_s / TS)
    fading = _run(inst, {k: v[:out - 5] for k, v in cols.items()})
    assert 0.0 < np.abs(fading["flap3_cmd_rad"][:50]).max()
    assert inst.get_state()[-1] > 0.0
    _run(inst, {k: v[:10] for k, v in cols.items()})
    assert inst.get_state()[-1] == 0.0
    # How the design allocates GLA (outer flaps only) is a closed-loop property of the
    # design, checked with the wing in tests/test_synthesis*.py and the SIL.


def test_inner_loop_first_engaged_output_is_neutral_and_fades_in(default_lib) -> None:
    inst = default_lib.instance("inner_loop")
    # long enough for the fade's trace to die out in the controller's slowest mode (the
    # default design's 8.5 Hz resonant GLA filter, ζ 0.008: time constant 2.2 s)
    n = 12000
    acc = np.sin(2 * np.pi * 8.5 * np.arange(n) * TS) * 20.0
    cols = {"mx_cmd_wt_nm": np.full(n, 5.0), "mx_wt_nm": np.full(n, -3.0),
            "gla_enable": np.ones(n)} | {f"acc{i}_m_s2": acc for i in range(1, 5)}
    y = _run(inst, cols | {"ctrl_enable": np.ones(n)})
    flaps = np.column_stack([y[f"flap{i}_cmd_rad"] for i in range(1, 5)])
    assert np.all(flaps[0] == 0.0)  # C·0 + D·(0·u): continuous with neutral
    slew = Config().inner_loop.flap_rate_limit_deg_s * DEG * TS
    assert np.abs(np.diff(flaps[:200], axis=0)).max() < 0.2 * slew  # no rate-limited kick
    fade_s = Config().engagement.fade_s
    assert inst.get_state()[-2] == 1.0 and inst.get_state()[-1] == 1.0
    # once faded in, the same as an inner loop that was engaged all along
    inst.reset()
    _full_fade(inst)
    ref = _run(inst, cols | {"ctrl_enable": np.ones(n)})
    late = slice(n - 200, n)
    ref_flaps = np.column_stack([ref[f"flap{i}_cmd_rad"] for i in range(1, 5)])
    assert np.abs(flaps[late] - ref_flaps[late]).max() < 0.05 * np.abs(ref_flaps).max()
    assert fade_s * 1.5 < n * TS
