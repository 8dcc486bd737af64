"""Simulation interface (paper §4.3): balance roll moment, tunnel scale → aircraft scale.

    M_x,AC = n_wings · k_M · M_x,WT

Only the right wing is in the tunnel; the left wing is assumed to contribute the same rolling
moment (anti-symmetric deflection), hence n_wings = 2. k_M is the moment scale (25^4 for a
Froude-scaled 1:25 model).
"""

from sewt.codegen.block import Block, Param, Signal, Symbols, make_function
from sewt.codegen.config import Config

INPUTS = [Signal("mx_wt_nm", "N*m", "balance roll moment, tunnel scale")]
OUTPUTS = [Signal("mx_ac_nm", "N*m", "wing roll moment, aircraft scale, both wings")]


def params_of(cfg: Config) -> list[Param]:
    s = cfg.sim_interface
    return [
        Param("moment_scale_wt_to_ac", "1", s.moment_scale_wt_to_ac, 1e-9, 1e15,
              key="sim_interface.moment_scale_wt_to_ac"),
        Param("n_wings", "1", s.n_wings, 1.0, 2.0, key="sim_interface.n_wings"),
    ]


def build(cfg: Config) -> Block:
    params = params_of(cfg)
    x, u, p = Symbols([], "x"), Symbols(INPUTS, "u"), Symbols(params, "p")
    mx_ac = p["n_wings"] * p["moment_scale_wt_to_ac"] * u["mx_wt_nm"]
    f = make_function("sim_interface", x, u, p, [], [mx_ac])
    return Block("sim_interface", __doc__ or "", INPUTS, OUTPUTS, [], params, f, "§4.3")
