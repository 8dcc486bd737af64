"""Pilot command model (paper §5.1, Fig. 8): RCAH blended into attitude control.

Within ±rcah_limit the stick roll rate s (limited to ±L = ±stick_rate_limit) passes through
and is integrated into the commanded angle Φ_int, so releasing the stick holds the attitude.
Beyond it, up to the hard ±bank_limit, the stick commands the angle directly — full stick is
the bank limit, a released stick the RCAH limit — and the rate path is zero. A weight
w = clamp((|Φ| − rcah) / blend_band, 0, 1) of the actual roll angle blends the two:

    Φ_cmd = (1 − w) Φ_int + w Φ_target,   Φ̇_cmd = (1 − w) s,
    Φ_target = clamp(±rcah + (bank − rcah) s / L, ±bank)   (sign of Φ)

w is continuous in Φ, so Φ_cmd and Φ̇_cmd are continuous in time. The reference model
(reference_model.py) forms its demanded rate (ω0/2ζ)(Φ_cmd − Φ_ref) + Φ̇_cmd, which is then
the same blend of the RCAH demand and the attitude demand (ω0/2ζ)(Φ_target − Φ_ref): the
attitude gain ω0/2ζ is the reference model's own, as the paper asks, and both demands are
saturated at ±L there. Where the integrator is not in charge (w > 0) it follows the actual
angle, Φ_int ← (1 − w)(Φ_int + Ts s) + w Φ, so that re-entering RCAH holds the angle the
aircraft is at instead of one the integrator ran ahead to.

Engagement (docs/control_law.md): while ctrl_enable is 0 the integrator tracks the actual
angle (Φ_int = Φ) and the stick authority is zero; after engagement the stick fades in,
s = smoothstep(f) · clamp(stick, ±L) with f rising from 0 to 1 over `stick_fade_s`. No
transcendental function is used: the step is bit-exact with any libm.
"""

import casadi as ca

from sewt.codegen.block import Block, Param, Signal, Symbols, clamp, make_function
from sewt.codegen.blocks.fade import fade_next, smoothstep
from sewt.codegen.config import DEG, Config

INPUTS = [
    Signal("stick_roll_rate_rad_s", "rad/s", "pilot stick roll-rate command"),
    Signal("phi_rad", "rad", "current roll angle from the roll simulation"),
    Signal("ctrl_enable", "1", "controller engaged (0/1)"),
]
OUTPUTS = [
    Signal("phi_cmd_rad", "rad", "pilot-commanded roll angle"),
    Signal("phi_dot_cmd_rad_s", "rad/s", "pilot-commanded roll rate"),
    Signal("attitude_weight", "1", "0 = RCAH, 1 = attitude control"),
]
STATES = [
    Signal("phi_cmd_int_rad", "rad", "integrated commanded roll angle"),
    Signal("stick_fade", "1", "stick authority fade-in since engagement, 0..1"),
]


def stick_rate_limit(cfg: Config) -> Param:
    """Shared with the reference model (one runtime parameter)."""
    return Param("stick_rate_limit_rad_s", "rad/s", cfg.pilot.stick_rate_limit_deg_s * DEG,
                 1e-3, 1.6, key="pilot.stick_rate_limit_deg_s", per_key=DEG)


def params_of(cfg: Config) -> list[Param]:
    c = cfg.pilot
    return [
        Param("rcah_limit_rad", "rad", c.rcah_limit_deg * DEG, 0.0, 1.5,
              key="pilot.rcah_limit_deg", per_key=DEG),
        Param("bank_limit_rad", "rad", c.bank_limit_deg * DEG, 0.0, 1.5,
              key="pilot.bank_limit_deg", per_key=DEG),
        stick_rate_limit(cfg),
        Param("blend_band_rad", "rad", c.blend_band_deg * DEG, 1e-4, 0.2,
              key="pilot.blend_band_deg", per_key=DEG),
        Param("stick_fade_s", "s", cfg.engagement.stick_fade_s, 0.001, 10.0,
              key="engagement.stick_fade_s"),
    ]


def build(cfg: Config) -> Block:
    ts = cfg.timing.ts_s
    params = params_of(cfg)
    x, u, p = Symbols(STATES, "x"), Symbols(INPUTS, "u"), Symbols(params, "p")
    rate_max = p["stick_rate_limit_rad_s"]
    rcah, bank = p["rcah_limit_rad"], p["bank_limit_rad"]
    engaged = u["ctrl_enable"] > 0.5
    fade = x["stick_fade"]
    stick = smoothstep(fade) * clamp(u["stick_roll_rate_rad_s"], -rate_max, rate_max)
    phi = u["phi_rad"]
    phi_int = x["phi_cmd_int_rad"]

    w = clamp((ca.fabs(phi) - rcah) / p["blend_band_rad"], 0.0, 1.0)
    side = ca.if_else(phi >= 0, 1.0, -1.0)
    target = clamp(side * rcah + (bank - rcah) * stick / rate_max, -bank, bank)
    phi_cmd = (1.0 - w) * phi_int + w * target
    follow = (1.0 - w) * (phi_int + ts * stick) + w * phi
    phi_int_next = clamp(ca.if_else(engaged, follow, phi), -bank, bank)
    fade_n = fade_next(fade, engaged, ts / p["stick_fade_s"])

    f = make_function(
        "pilot_command", x, u, p, [phi_int_next, fade_n], [phi_cmd, (1.0 - w) * stick, w]
    )
    return Block("pilot_command", __doc__ or "", INPUTS, OUTPUTS, STATES, params, f, "§5.1 Fig. 8")
