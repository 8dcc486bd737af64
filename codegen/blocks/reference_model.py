"""Reference model (paper §5.1): second order with rate feed-forward, as a saturated
command filter that never demands more than the stick rate limit L.

The paper's model, Φ̈_ref = ω0² (Φ_cmd − Φ_ref) + 2ζω0 (Φ̇_cmd − Φ̇_ref), is rewritten as a
first-order lag of the reference rate towards a demanded rate v:

    v     = (ω0 / 2ζ) (Φ_cmd − Φ_ref) + Φ̇_cmd
    Φ̈_ref = clamp(2ζω0 (clamp(v, ±L) − Φ̇_ref), ±a_max)

Unsaturated (|v| ≤ L, small accelerations) this is the paper's equation exactly. Its
transfer function from a pure rate command, (2ζω0 s + ω0²)/(s² + 2ζω0 s + ω0²), has a zero
that made p_ref overshoot a 15 °/s stick to 17.7 °/s (PITFALLS); the saturation of v bounds
p_ref at L (below it, a partial stick is still overshot as in the paper, 7.5 → 8.6 °/s):
with semi-implicit Euler,

    Φ̇_ref,k+1 = Φ̇_ref,k + Ts Φ̈_ref = (1 − α) Φ̇_ref,k + α clamp(v, ±L),  0 ≤ α ≤ 2ζω0 Ts ≤ 0.2

is a convex combination of two numbers inside ±L, so |Φ̇_ref| ≤ L at every step whatever the
inputs (the final clamp to ±L only removes rounding). p_ref is the commanded rate smoothed by
a lag of time constant 1/(2ζω0) (0.31 s by default), and the angle reference is its integral,
Φ_ref,k+1 = Φ_ref,k + Ts Φ̇_ref,k+1: consistent with it by construction. a_max bounds the
reference acceleration, hence the feed-forward moment, of a stick reversal. In attitude mode
(pilot_command.py) v is the attitude demand (ω0/2ζ)(Φ_target − Φ_ref), saturated the same way,
so the RCAH → attitude switch cannot make p_ref dip and rebound.

Engagement: while ctrl_enable is 0 the reference tracks the aircraft, Φ_ref = Φ,
Φ̇_ref = clamp(p, ±L), and Φ̈_ref = 0. Saturations only: no transcendental function.
"""

import casadi as ca

from sewt.codegen.block import Block, Param, Signal, Symbols, clamp, make_function
from sewt.codegen.blocks.pilot_command import stick_rate_limit
from sewt.codegen.config import DEG, Config

INPUTS = [
    Signal("phi_cmd_rad", "rad", "commanded roll angle"),
    Signal("phi_dot_cmd_rad_s", "rad/s", "commanded roll rate (feed-forward)"),
    Signal("phi_rad", "rad", "roll angle (aircraft simulation), tracked while not engaged"),
    Signal("p_rad_s", "rad/s", "roll rate (aircraft simulation), tracked while not engaged"),
    Signal("ctrl_enable", "1", "controller engaged (0/1)"),
]
OUTPUTS = [
    Signal("phi_ref_rad", "rad", "reference roll angle"),
    Signal("phi_dot_ref_rad_s", "rad/s", "reference roll rate"),
    Signal("phi_ddot_ref_rad_s2", "rad/s^2", "reference roll acceleration"),
]
STATES = [
    Signal("phi_ref_rad", "rad", "reference roll angle"),
    Signal("phi_dot_ref_rad_s", "rad/s", "reference roll rate"),
]


def params_of(cfg: Config) -> list[Param]:
    r = cfg.reference
    return [
        Param("omega0_rad_s", "rad/s", r.omega0_rad_s, 1e-3, 50.0, key="reference.omega0_rad_s"),
        Param("zeta", "1", r.zeta, 1e-3, 2.0, key="reference.zeta"),
        stick_rate_limit(cfg),
        Param("ref_accel_limit_rad_s2", "rad/s^2", r.accel_limit_deg_s2 * DEG, 1e-3, 20.0,
              key="reference.accel_limit_deg_s2", per_key=DEG),
    ]


def build(cfg: Config) -> Block:
    ts = cfg.timing.ts_s
    params = params_of(cfg)
    x, u, p = Symbols(STATES, "x"), Symbols(INPUTS, "u"), Symbols(params, "p")
    w0, zeta = p["omega0_rad_s"], p["zeta"]
    lim, a_max = p["stick_rate_limit_rad_s"], p["ref_accel_limit_rad_s2"]
    engaged = u["ctrl_enable"] > 0.5
    angle, rate = x["phi_ref_rad"], x["phi_dot_ref_rad_s"]
    demand = w0 / (2.0 * zeta) * (u["phi_cmd_rad"] - angle) + u["phi_dot_cmd_rad_s"]
    accel = clamp(2.0 * zeta * w0 * (clamp(demand, -lim, lim) - rate), -a_max, a_max)
    rate_next = clamp(rate + ts * accel, -lim, lim)
    angle_next = angle + ts * rate_next
    x_next = [ca.if_else(engaged, angle_next, u["phi_rad"]),
              ca.if_else(engaged, rate_next, clamp(u["p_rad_s"], -lim, lim))]
    y = [angle, rate, ca.if_else(engaged, accel, 0.0)]
    f = make_function("reference_model", x, u, p, x_next, y)
    doc = __doc__ or ""
    return Block("reference_model", doc, INPUTS, OUTPUTS, STATES, params, f, "§5.1 Fig. 8")
