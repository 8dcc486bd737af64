"""DAQ map (paper §6): raw DAQ counts → SI, one scale and offset per channel.

    value = raw · scale + offset

written as one multiply and one add (no fused multiply-add: the build pins
-ffp-contract=off), which is also how cantools scales a DBC signal, so decoding on the
target can be compared with cantools bit for bit.
"""

from sewt.codegen.block import Block, Param, Signal, Symbols, make_function
from sewt.codegen.config import Config

CHANNELS = [
    ("balance_mx", "mx_wt_nm", "N*m", "balance roll moment"),
    ("acc1", "acc1_m_s2", "m/s^2", "wing-tip acceleration 1 (leading edge, inboard)"),
    ("acc2", "acc2_m_s2", "m/s^2", "wing-tip acceleration 2 (trailing edge, inboard)"),
    ("acc3", "acc3_m_s2", "m/s^2", "wing-tip acceleration 3 (leading edge, tip)"),
    ("acc4", "acc4_m_s2", "m/s^2", "wing-tip acceleration 4 (trailing edge, tip)"),
]
INPUTS = [Signal(f"{ch}_raw", "counts", f"{doc}, raw") for ch, _, _, doc in CHANNELS]
OUTPUTS = [Signal(name, unit, doc) for _, name, unit, doc in CHANNELS]


def params_of(cfg: Config) -> list[Param]:
    params: list[Param] = []
    for ch, _, unit, _ in CHANNELS:
        c = getattr(cfg.daq, ch)
        params.append(Param(f"{ch}_scale", f"{unit}/count", c.scale, -1e9, 1e9,
                            key=f"daq.{ch}.scale"))
        params.append(Param(f"{ch}_offset", unit, c.offset, -1e9, 1e9, key=f"daq.{ch}.offset"))
    return params


def build(cfg: Config) -> Block:
    params = params_of(cfg)
    x, u, p = Symbols([], "x"), Symbols(INPUTS, "u"), Symbols(params, "p")
    y = [u[f"{ch}_raw"] * p[f"{ch}_scale"] + p[f"{ch}_offset"] for ch, *_ in CHANNELS]
    f = make_function("daq_map", x, u, p, [], y)
    return Block("daq_map", __doc__ or "", INPUTS, OUTPUTS, [], params, f, "§6")
