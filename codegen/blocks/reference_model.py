"""Reference model (paper §5.1): second order with rate feed-forward.

    Φ̈_ref = ω0² (Φ_cmd − Φ_ref) + 2ζω0 (Φ̇_cmd − Φ̇_ref)

Feeding the commanded rate into the damping term is the rate feed-forward: a pure rate
command is tracked without the lag of a plain second-order filter on the angle.
Integrated with semi-implicit Euler (rate first, then angle with the new rate), which keeps
the discrete poles inside the unit circle for any ω0·Ts < 1.
"""

from sewt.codegen.block import Block, Param, Signal, Symbols, make_function
from sewt.codegen.config import Config

INPUTS = [
    Signal("phi_cmd_rad", "rad", "commanded roll angle"),
    Signal("phi_dot_cmd_rad_s", "rad/s", "commanded roll rate (feed-forward)"),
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


def build(cfg: Config) -> Block:
    r, ts = cfg.reference, cfg.timing.ts_s
    params = [
        Param("omega0_rad_s", "rad/s", r.omega0_rad_s, 1e-3, 50.0),
        Param("zeta", "1", r.zeta, 1e-3, 2.0),
    ]
    x, u, p = Symbols(STATES, "x"), Symbols(INPUTS, "u"), Symbols(params, "p")
    w0, zeta = p["omega0_rad_s"], p["zeta"]
    angle, rate = x["phi_ref_rad"], x["phi_dot_ref_rad_s"]
    accel = w0 * w0 * (u["phi_cmd_rad"] - angle) + 2.0 * zeta * w0 * (
        u["phi_dot_cmd_rad_s"] - rate
    )
    rate_next = rate + ts * accel
    angle_next = angle + ts * rate_next
    f = make_function("reference_model", x, u, p, [angle_next, rate_next], [angle, rate, accel])
    doc = __doc__ or ""
    return Block("reference_model", doc, INPUTS, OUTPUTS, STATES, params, f, "§5.1 Fig. 8")
