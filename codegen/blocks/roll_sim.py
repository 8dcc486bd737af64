"""Roll simulation (paper Eqs. 5–6): linearised roll dynamics of the whole aircraft.

    ṗ = (J_zz · M_x + J_zx · M_z) / (J_xx J_zz − J_zx²),   M_x = M_x,AC + L_p · p + M_other
    Φ̇ = p

M_x,AC (both wings) comes from the tunnel via the simulation interface; roll damping L_p
and the other components' moment are estimates of what the clamped wing cannot show. Integrated with
semi-implicit Euler at Ts: p_k+1 = p_k + Ts ṗ_k, then Φ_k+1 = Φ_k + Ts p_k+1. The outputs are
the state at the start of the step (what the controller sees) and ṗ_k.

The simulated flight starts at engagement: while ctrl_enable is 0 (disarmed, controller off,
fault) the aircraft is parked wings level at rest (Φ = p = ṗ = 0). A balance that reads a
bias or a gust with the flaps neutral would otherwise roll the simulated aircraft away
(a 1 N·m bias gives p → 30 °/s), and the controller would engage on a runaway.
"""

import casadi as ca

from sewt.codegen.block import Block, Param, Signal, Symbols, make_function
from sewt.codegen.config import Config

INPUTS = [
    Signal("mx_ac_nm", "N*m", "wing roll moment, aircraft scale"),
    Signal("mz_ac_nm", "N*m", "yaw moment, aircraft scale (negligible in the paper's test)"),
    Signal("ctrl_enable", "1", "controller engaged (0/1): the simulated flight runs"),
]
OUTPUTS = [
    Signal("phi_rad", "rad", "roll angle"),
    Signal("p_rad_s", "rad/s", "roll rate"),
    Signal("pdot_rad_s2", "rad/s^2", "roll acceleration"),
]
STATES = [Signal("phi_rad", "rad", "roll angle"), Signal("p_rad_s", "rad/s", "roll rate")]


def params_of(cfg: Config) -> list[Param]:
    r, k = cfg.roll_sim, "roll_sim."
    return [
        Param("jxx_kgm2", "kg*m^2", r.jxx_kgm2, 1e-9, 1e12, key=k + "jxx_kgm2"),
        Param("jzz_kgm2", "kg*m^2", r.jzz_kgm2, 1e-9, 1e12, key=k + "jzz_kgm2"),
        Param("jzx_kgm2", "kg*m^2", r.jzx_kgm2, -1e12, 1e12, key=k + "jzx_kgm2"),
        Param("roll_damping_nms_rad", "N*m*s/rad", r.roll_damping_nms_rad, -1e12, 0.0,
              key=k + "roll_damping_nms_rad"),
        Param("m_other_nm", "N*m", r.m_other_nm, -1e12, 1e12, key=k + "m_other_nm"),
    ]


def build(cfg: Config) -> Block:
    ts = cfg.timing.ts_s
    params = params_of(cfg)
    x, u, p = Symbols(STATES, "x"), Symbols(INPUTS, "u"), Symbols(params, "p")
    jxx, jzz, jzx = p["jxx_kgm2"], p["jzz_kgm2"], p["jzx_kgm2"]
    phi, rate = x["phi_rad"], x["p_rad_s"]
    mx = u["mx_ac_nm"] + p["roll_damping_nms_rad"] * rate + p["m_other_nm"]
    pdot = (jzz * mx + jzx * u["mz_ac_nm"]) / (jxx * jzz - jzx * jzx)
    rate_next = rate + ts * pdot
    phi_next = phi + ts * rate_next
    flying = u["ctrl_enable"] > 0.5
    x_next = [ca.if_else(flying, phi_next, 0.0), ca.if_else(flying, rate_next, 0.0)]
    f = make_function("roll_sim", x, u, p, x_next, [phi, rate, ca.if_else(flying, pdot, 0.0)])
    return Block("roll_sim", __doc__ or "", INPUTS, OUTPUTS, STATES, params, f, "Eqs. 5-6")
