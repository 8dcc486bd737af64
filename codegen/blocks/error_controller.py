"""Error controller (paper §5.1, Fig. 9): PID on the roll angle through one common integrator.

With e_Φ = Φ_ref − Φ and e_p = Φ̇_ref − p, the integrator z takes all three paths:

    z_k+1 = clamp(z_k + Ts (k_int e_Φ + k_angle e_p) + k_rate (e_p,k − e_p,k−1), ±z_max)
    ṗ_cmd = Φ̈_ref + z_k+1

k_int e_Φ integrates to the I term, k_angle e_p (= k_angle ė_Φ) to the P term on angle, and the
increment of k_rate e_p to the D term. Because every path runs through z, clamping z is a
complete anti-windup. With a perfect inner loop the error obeys s³ + k_rate s² + k_angle s +
k_int = 0; the defaults put all three poles at −1 rad/s, slow enough beside the robust
inner loop (W_ref at 10 rad/s) to keep ≈ 46° of outer-loop phase margin.
"""

from sewt.codegen.block import Block, Param, Signal, Symbols, clamp, make_function
from sewt.codegen.config import Config

INPUTS = [
    Signal("phi_ref_rad", "rad", "reference roll angle"),
    Signal("phi_dot_ref_rad_s", "rad/s", "reference roll rate"),
    Signal("phi_ddot_ref_rad_s2", "rad/s^2", "reference roll acceleration (feed-forward)"),
    Signal("phi_rad", "rad", "roll angle (aircraft simulation)"),
    Signal("p_rad_s", "rad/s", "roll rate (aircraft simulation)"),
]
OUTPUTS = [
    Signal("pdot_cmd_ac_rad_s2", "rad/s^2", "commanded roll acceleration, aircraft scale"),
    Signal("correction_rad_s2", "rad/s^2", "error-controller correction (integrator output)"),
]
STATES = [
    Signal("integrator_rad_s2", "rad/s^2", "common integrator"),
    Signal("rate_error_prev_rad_s", "rad/s", "rate error of the previous step"),
]


def build(cfg: Config) -> Block:
    e, ts = cfg.error_controller, cfg.timing.ts_s
    params = [
        Param("k_rate_1_s", "1/s", e.k_rate_1_s, 0.0, 1e3),
        Param("k_angle_1_s2", "1/s^2", e.k_angle_1_s2, 0.0, 1e4),
        Param("k_int_1_s3", "1/s^3", e.k_int_1_s3, 0.0, 1e5),
        Param("integrator_limit_rad_s2", "rad/s^2", e.integrator_limit_rad_s2, 0.0, 100.0),
    ]
    x, u, p = Symbols(STATES, "x"), Symbols(INPUTS, "u"), Symbols(params, "p")
    e_angle = u["phi_ref_rad"] - u["phi_rad"]
    e_rate = u["phi_dot_ref_rad_s"] - u["p_rad_s"]
    z_lim = p["integrator_limit_rad_s2"]
    increment = ts * (p["k_int_1_s3"] * e_angle + p["k_angle_1_s2"] * e_rate) + p["k_rate_1_s"] * (
        e_rate - x["rate_error_prev_rad_s"]
    )
    z_next = clamp(x["integrator_rad_s2"] + increment, -z_lim, z_lim)
    pdot_cmd = u["phi_ddot_ref_rad_s2"] + z_next
    f = make_function("error_controller", x, u, p, [z_next, e_rate], [pdot_cmd, z_next])
    doc = __doc__ or ""
    return Block("error_controller", doc, INPUTS, OUTPUTS, STATES, params, f, "§5.1 Fig. 9")
