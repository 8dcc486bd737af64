"""Pilot command model (paper §5.1, Fig. 8): RCAH blended into attitude control.

Within ±rcah_limit the stick roll rate (limited to ±stick_rate_limit) passes through and is
integrated into the commanded angle, so releasing the stick holds the attitude. Beyond it,
up to the hard ±bank_limit, the stick commands the angle directly — full stick is the bank
limit, a released stick the RCAH limit — and the rate path is zero. A weight w in [0, 1],
ramping over `blend_band` beyond the RCAH limit, makes the switch continuous in Φ.

In attitude mode the commanded angle approaches its target through a first-order lag of
rate ω0 / (2ζ): the angle-per-rate gain 2ζ/ω0 of the reference model, so that the hand-over
has the reference model's own dynamics. The integrator is clamped to the hard limit.
"""

import casadi as ca

from sewt.codegen.block import Block, Param, Signal, Symbols, clamp, make_function
from sewt.codegen.config import DEG, Config

INPUTS = [
    Signal("stick_roll_rate_rad_s", "rad/s", "pilot stick roll-rate command"),
    Signal("phi_rad", "rad", "current roll angle from the roll simulation"),
]
OUTPUTS = [
    Signal("phi_cmd_rad", "rad", "pilot-commanded roll angle"),
    Signal("phi_dot_cmd_rad_s", "rad/s", "pilot-commanded roll rate"),
    Signal("attitude_weight", "1", "0 = RCAH, 1 = attitude control"),
]
STATES = [Signal("phi_cmd_int_rad", "rad", "integrated commanded roll angle")]


def build(cfg: Config) -> Block:
    c, r, ts = cfg.pilot, cfg.reference, cfg.timing.ts_s
    params = [
        Param("rcah_limit_rad", "rad", c.rcah_limit_deg * DEG, 0.0, 1.5),
        Param("bank_limit_rad", "rad", c.bank_limit_deg * DEG, 0.0, 1.5),
        Param("stick_rate_limit_rad_s", "rad/s", c.stick_rate_limit_deg_s * DEG, 0.0, 1.6),
        Param("blend_band_rad", "rad", c.blend_band_deg * DEG, 1e-4, 0.2),
        Param("omega0_rad_s", "rad/s", r.omega0_rad_s, 1e-3, 50.0),
        Param("zeta", "1", r.zeta, 1e-3, 2.0),
    ]
    x, u, p = Symbols(STATES, "x"), Symbols(INPUTS, "u"), Symbols(params, "p")
    rate_max = p["stick_rate_limit_rad_s"]
    rcah, bank = p["rcah_limit_rad"], p["bank_limit_rad"]
    stick = clamp(u["stick_roll_rate_rad_s"], -rate_max, rate_max)
    phi = u["phi_rad"]
    phi_int = x["phi_cmd_int_rad"]

    w = clamp((ca.fabs(phi) - rcah) / p["blend_band_rad"], 0.0, 1.0)
    side = ca.if_else(phi >= 0, 1.0, -1.0)
    target = clamp(side * rcah + (bank - rcah) * stick / rate_max, -bank, bank)
    lag_rate = p["omega0_rad_s"] / (2.0 * p["zeta"])
    phi_int_dot = (1.0 - w) * stick + w * lag_rate * (target - phi_int)
    phi_int_next = clamp(phi_int + ts * phi_int_dot, -bank, bank)

    f = make_function(
        "pilot_command", x, u, p, [phi_int_next], [phi_int, (1.0 - w) * stick, w]
    )
    return Block("pilot_command", __doc__ or "", INPUTS, OUTPUTS, STATES, params, f, "§5.1 Fig. 8")
