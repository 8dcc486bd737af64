"""Error controller (paper §5.1, Fig. 9): PID on the roll angle through one common integrator,
against the response the inner loop is designed to give (implicit model following).

The inner loop tracks its command r = M_x,cmd through the ideal reference W_ref (§5.2,
Fig. 10: second order, ω_id, ζ_id), so the aircraft answers Φ̈_ref with W_ref·Φ̈_ref, not
instantly. Compared with Φ_ref itself, that designed lag looks like an angle error of
τ·Δp (τ = 2ζ_id/ω_id ≈ 0.14 s) after every rate change, which the integrator then recovers
by rolling faster than p_ref (p 23 °/s against a 15 °/s stick, issue 11). The errors are
therefore taken against the ideal reference of the outer loop, Φ_id = W_ref·Φ_ref and its
rate p_id = dΦ_id/dt (= W_ref·Φ̇_ref), one second-order filter on the angle:

    ṗ_id = ω_id² (Φ_ref − Φ_id) − 2ζ_id ω_id p_id,   Φ̇_id = p_id

    e_Φ = Φ_id − Φ,   e_p = p_id − p
    z_k+1 = clamp(z_k + Ts (k_int e_Φ + k_angle e_p) + k_rate (e_p,k − e_p,k−1), ±z_max)
    ṗ_cmd = Φ̈_ref + z_k+1

The feed-forward Φ̈_ref goes to the inner loop unfiltered (it is r). k_int e_Φ integrates to
the I term, k_angle e_p (= k_angle ė_Φ) to the P term on angle, and the increment of k_rate
e_p to the D term. Because every path runs through z, clamping z is a complete anti-windup.
With an inner loop that achieves W_ref the error obeys s³ + k_rate s² + k_angle s + k_int = 0;
the gains default to the ones the design file was tuned with, the outer loop closed
(metadata loop_tuning.error_controller), else all three poles at −1 rad/s. ω_id, ζ_id
default to the design file's weights (`ref_omega_rad_s`, `ref_zeta`), else 10 rad/s, 0.7;
W_ref is integrated with semi-implicit Euler like the other blocks. Filtering the angle
(not integrating p_id) keeps Φ_id anchored to Φ_ref: no second open-loop integrator whose
rounding could drift apart from the reference's (it did by 1.5 % of the flap range in a
single-precision build).

Engagement: while ctrl_enable is 0 the integrator is held at the value that gives zero
correction (z = 0), the ideal reference sits on the reference (Φ_id = Φ_ref,
p_id = Φ̇_ref) and the stored rate error follows the present one, so the D increment of the
first engaged step is k_rate times one step's change, not a jump from a stale value. With
the reference tracking the aircraft (reference_model.py) both errors are zero at
engagement and ṗ_cmd starts at Φ̈_ref = 0: no integrator runs open loop while disengaged.
"""

import casadi as ca

from sewt.codegen.block import Block, Param, Signal, Symbols, clamp, make_function
from sewt.codegen.config import Config
from sewt.codegen.design_file import Design, load_design

INPUTS = [
    Signal("phi_ref_rad", "rad", "reference roll angle"),
    Signal("phi_dot_ref_rad_s", "rad/s", "reference roll rate"),
    Signal("phi_ddot_ref_rad_s2", "rad/s^2", "reference roll acceleration (feed-forward)"),
    Signal("phi_rad", "rad", "roll angle (aircraft simulation)"),
    Signal("p_rad_s", "rad/s", "roll rate (aircraft simulation)"),
    Signal("ctrl_enable", "1", "controller engaged (0/1)"),
]
OUTPUTS = [
    Signal("pdot_cmd_ac_rad_s2", "rad/s^2", "commanded roll acceleration, aircraft scale"),
    Signal("correction_rad_s2", "rad/s^2", "error-controller correction (integrator output)"),
]
STATES = [
    Signal("integrator_rad_s2", "rad/s^2", "common integrator"),
    Signal("rate_error_prev_rad_s", "rad/s", "rate error of the previous step"),
    Signal("phi_id_rad", "rad", "ideal roll angle, W_ref applied to the reference"),
    Signal("p_id_rad_s", "rad/s", "ideal roll rate, the rate of phi_id"),
]


def ideal_reference(cfg: Config, design: Design | None) -> tuple[float, float]:
    """ω_id [rad/s], ζ_id of W_ref: the configuration, else the design's weights, else 10, 0.7."""
    e = cfg.error_controller
    weights = design.metadata.get("weights", {}) if design is not None else {}
    omega = e.ideal_omega_rad_s or float(weights.get("ref_omega_rad_s", 10.0))
    zeta = e.ideal_zeta or float(weights.get("ref_zeta", 0.7))
    return omega, zeta


DEFAULT_GAINS = {"k_rate_1_s": 3.0, "k_angle_1_s2": 3.0, "k_int_1_s3": 1.0}  # (s + 1)³


def error_gains(cfg: Config, design: Design | None) -> dict[str, float]:
    """k_rate, k_angle, k_int: the configuration's, else the ones the design was tuned with
    (the outer loop is part of the design: docs/synthesis.md), else poles at (s + 1)³."""
    meta = design.metadata if design is not None else {}
    tuned = meta.get("loop_tuning", {}).get("error_controller", {})
    out = {}
    for k, dflt in DEFAULT_GAINS.items():
        v = getattr(cfg.error_controller, k)
        out[k] = float(v) if v is not None else float(tuned.get(k, dflt))
    return out


def params_of(cfg: Config, design: Design | None) -> list[Param]:
    """`design` None: the W_ref defaults without a design (for the config's bound check)."""
    e = cfg.error_controller
    omega_id, zeta_id = ideal_reference(cfg, design)
    g = error_gains(cfg, design)
    k = "error_controller."
    return [
        Param("k_rate_1_s", "1/s", g["k_rate_1_s"], 0.0, 1e3, key=k + "k_rate_1_s"),
        Param("k_angle_1_s2", "1/s^2", g["k_angle_1_s2"], 0.0, 1e4, key=k + "k_angle_1_s2"),
        Param("k_int_1_s3", "1/s^3", g["k_int_1_s3"], 0.0, 1e5, key=k + "k_int_1_s3"),
        Param("integrator_limit_rad_s2", "rad/s^2", e.integrator_limit_rad_s2, 0.0, 100.0,
              key=k + "integrator_limit_rad_s2"),
        Param("ideal_omega_rad_s", "rad/s", omega_id, 0.1, 200.0,
              key=k + "ideal_omega_rad_s" if e.ideal_omega_rad_s else ""),
        Param("ideal_zeta", "1", zeta_id, 0.1, 2.0, key=k + "ideal_zeta" if e.ideal_zeta else ""),
    ]


def build(cfg: Config, design: Design | None = None) -> Block:
    ts = cfg.timing.ts_s
    params = params_of(cfg, design or load_design(cfg.inner_loop.design_file, ts))
    x, u, p = Symbols(STATES, "x"), Symbols(INPUTS, "u"), Symbols(params, "p")
    engaged = u["ctrl_enable"] > 0.5
    w_id, z_id = p["ideal_omega_rad_s"], p["ideal_zeta"]
    phi_id, p_id = x["phi_id_rad"], x["p_id_rad_s"]
    e_angle = phi_id - u["phi_rad"]
    e_rate = p_id - u["p_rad_s"]
    z_lim = p["integrator_limit_rad_s2"]
    increment = ts * (p["k_int_1_s3"] * e_angle + p["k_angle_1_s2"] * e_rate) + p["k_rate_1_s"] * (
        e_rate - x["rate_error_prev_rad_s"]
    )
    z_next = ca.if_else(engaged, clamp(x["integrator_rad_s2"] + increment, -z_lim, z_lim), 0.0)
    pdot_cmd = u["phi_ddot_ref_rad_s2"] + z_next
    pdot_id = w_id * w_id * (u["phi_ref_rad"] - phi_id) - 2.0 * z_id * w_id * p_id
    p_id_next = p_id + ts * pdot_id
    ideal_next = [
        ca.if_else(engaged, phi_id + ts * p_id_next, u["phi_ref_rad"]),
        ca.if_else(engaged, p_id_next, u["phi_dot_ref_rad_s"]),
    ]
    x_next = [z_next, e_rate, *ideal_next]
    f = make_function("error_controller", x, u, p, x_next, [pdot_cmd, z_next])
    doc = __doc__ or ""
    return Block("error_controller", doc, INPUTS, OUTPUTS, STATES, params, f, "§5.1 Fig. 9")
