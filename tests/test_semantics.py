"""Semantic checks of the generated C against independent references (with tolerances)."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from sewt.codegen.config import DEG, Config

TS = 0.001


def _run(inst, columns: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    n = len(next(iter(columns.values())))
    u = np.column_stack([np.broadcast_to(columns.get(name, 0.0), n) for name in inst.inputs])
    y = inst.run(u)
    return {name: y[:, i] for i, name in enumerate(inst.outputs)}


def test_reference_model_matches_python_control(default_lib) -> None:
    inst = default_lib.instance("reference_model")
    w0, zeta = 2.0, 0.8
    sys_c = control.ss(
        [[0, 1], [-w0**2, -2 * zeta * w0]], [[0, 0], [w0**2, 2 * zeta * w0]],
        np.eye(2), np.zeros((2, 2)),
    )
    t = np.arange(0, 12, TS)
    rate_cmd = np.where((t > 0.5) & (t < 6), 15 * DEG, 0.0)
    angle_cmd = np.cumsum(rate_cmd) * TS
    out = _run(inst, {"phi_cmd_rad": angle_cmd, "phi_dot_cmd_rad_s": rate_cmd})
    ref = control.forced_response(sys_c, t, np.vstack([angle_cmd, rate_cmd]))
    # Outputs are the state at the start of each step.
    np.testing.assert_allclose(out["phi_ref_rad"], ref.outputs[0], atol=2e-3 * angle_cmd.max())
    np.testing.assert_allclose(out["phi_dot_ref_rad_s"], ref.outputs[1], atol=3e-3 * 15 * DEG)
    # Rate feed-forward: a pure rate command is followed with no steady lag in rate.
    assert out["phi_dot_ref_rad_s"][5900] == pytest.approx(15 * DEG, rel=1e-3)


def _pilot(default_lib, stick_deg_s: float, phi_deg: float, steps: int, x0: float = 0.0):
    inst = default_lib.instance("pilot_command")
    inst.set_state([x0 * DEG])
    out = _run(inst, {"stick_roll_rate_rad_s": np.full(steps, stick_deg_s * DEG),
                      "phi_rad": np.full(steps, phi_deg * DEG)})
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
    full = _pilot(default_lib, sign * 15.0, sign * 50.0, 20000, x0=sign * 40.0)
    assert np.all(full["attitude_weight"] == 1.0)
    assert np.all(full["phi_dot_cmd_rad_s"] == 0.0)
    assert full["phi_cmd_rad"][-1] == pytest.approx(sign * 60.0, abs=1e-6)  # full stick: 60°
    released = _pilot(default_lib, 0.0, sign * 50.0, 20000, x0=sign * 60.0)
    assert released["phi_cmd_rad"][-1] == pytest.approx(sign * 35.0, abs=1e-6)  # back to 35°


def test_pilot_hard_limit_60_deg_and_smooth_blend(default_lib) -> None:
    out = _pilot(default_lib, 15.0, 0.0, 10000)  # RCAH integrates 15°/s for 10 s
    assert out["phi_cmd_rad"].max() == pytest.approx(60.0)
    assert np.all(out["phi_cmd_rad"] <= 60.0 + 1e-12)
    mid = _pilot(default_lib, 15.0, 36.0, 1)  # halfway into the 2° blend band
    assert mid["attitude_weight"][0] == pytest.approx(0.5)
    assert mid["phi_dot_cmd_rad_s"][0] == pytest.approx(7.5)


def test_roll_sim_eq5_and_integration(default_lib) -> None:
    inst = default_lib.instance("roll_sim")
    names = inst.params
    p = inst.get_params()
    for name, value in {"jxx_kgm2": 1e7, "jzz_kgm2": 2e7, "jzx_kgm2": 1e6,
                        "roll_damping_nms_rad": -1e6, "m_other_nm": 0.0}.items():
        p[names.index(name)] = value
    inst.set_params(p)
    inst.set_state([0.0, 0.1])  # Φ = 0, p = 0.1 rad/s
    y = inst.step([1e6, 5e5])
    # Eq. 5 by hand: M_x = 1e6 - 1e6*0.1 = 9e5; (2e7*9e5 + 1e6*5e5) / (1e7*2e7 - 1e12)
    assert y[2] == pytest.approx(18.5 / 199.0, rel=1e-12)
    assert (y[0], y[1]) == (0.0, 0.1)
    phi, rate = inst.get_state()
    assert rate == pytest.approx(0.1 + TS * 18.5 / 199.0, rel=1e-12)
    assert phi == pytest.approx(TS * rate, rel=1e-12)  # semi-implicit Euler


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
    g = Config().error_controller
    # Constant angle error: z grows by Ts * k_int * e each step.
    y = _run(inst, {"phi_ref_rad": np.full(3, 0.1)})
    assert y["correction_rad_s2"] == pytest.approx([1, 2, 3] * np.array(TS * g.k_int_1_s3 * 0.1))
    inst.reset()
    # A rate-error step: the D path adds k_rate * Δe once, the P path Ts * k_angle * e per step.
    y = _run(inst, {"phi_dot_ref_rad_s": np.full(2, 0.2)})
    assert y["correction_rad_s2"][0] == pytest.approx(
        g.k_rate_1_s * 0.2 + TS * g.k_angle_1_s2 * 0.2)
    assert y["correction_rad_s2"][1] - y["correction_rad_s2"][0] == pytest.approx(
        TS * g.k_angle_1_s2 * 0.2)
    inst.reset()
    y = _run(inst, {"phi_ref_rad": np.full(100000, 10.0)})
    assert y["correction_rad_s2"].max() == pytest.approx(g.integrator_limit_rad_s2)  # clamp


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
    inst.reset()
    acc = np.sin(2 * np.pi * 8.5 * np.arange(n) * TS) * 20.0
    cols = {f"acc{i}_m_s2": acc for i in range(1, 5)} | {"ctrl_enable": np.ones(n)}
    gla_off = _run(inst, cols)
    inst.reset()
    gla_on = _run(inst, cols | {"gla_enable": np.ones(n)})
    assert np.all(gla_off["flap3_cmd_rad"] == 0.0)
    assert np.abs(gla_on["flap3_cmd_rad"]).max() > 1e-3
    # How the design allocates GLA (outer flaps only) is a closed-loop property of the
    # design, checked with the wing in tests/test_synthesis*.py and the SIL.
