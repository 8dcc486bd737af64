"""Control interface (paper Eq. 8): commanded roll acceleration → commanded tunnel roll moment.

    M_x,cmd,WT = ½ · J_xx,WT · k_WT-AC · ṗ_cmd,AC

The ½ accounts for the single wing in the tunnel; k_WT-AC scales the acceleration between
the domains. The clamped wing cannot roll, so the roll acceleration is emulated by the moment.
"""

from sewt.codegen.block import Block, Param, Signal, Symbols, make_function
from sewt.codegen.config import Config

INPUTS = [Signal("pdot_cmd_ac_rad_s2", "rad/s^2", "commanded roll acceleration, aircraft scale")]
OUTPUTS = [Signal("mx_cmd_wt_nm", "N*m", "commanded roll moment, tunnel scale")]


def params_of(cfg: Config) -> list[Param]:
    c = cfg.control_interface
    return [
        Param("jxx_wt_kgm2", "kg*m^2", c.jxx_wt_kgm2, 1e-9, 1e12,
              key="control_interface.jxx_wt_kgm2"),
        Param("k_wt_ac", "1", c.k_wt_ac, 1e-9, 1e9, key="control_interface.k_wt_ac"),
    ]


def build(cfg: Config) -> Block:
    params = params_of(cfg)
    x, u, p = Symbols([], "x"), Symbols(INPUTS, "u"), Symbols(params, "p")
    mx = 0.5 * p["jxx_wt_kgm2"] * p["k_wt_ac"] * u["pdot_cmd_ac_rad_s2"]
    f = make_function("control_interface", x, u, p, [], [mx])
    return Block("control_interface", __doc__ or "", INPUTS, OUTPUTS, [], params, f, "Eq. 8")
