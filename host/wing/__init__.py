"""Stand-in aeroelastic wing (paper Eq. 7): the tunnel wing for design and SIL.

    from sewt.host.wing import load_wing, WingPlant
    wing = load_wing()                   # the shipped default, or a .toml / .mat / .npz path
    plant = WingPlant(wing, dt_s=1/3000)
    out = plant.step(flap_cmd_rad, gust_m_s)   # out.mx_wt_nm, out.acc_m_s2, ...
"""

from sewt.host.wing.model import INPUTS, OUTPUTS, PERFORMANCE, WingModel, load_wing
from sewt.host.wing.plant import WingOutputs, WingPlant

__all__ = [
    "INPUTS",
    "OUTPUTS",
    "PERFORMANCE",
    "WingModel",
    "WingOutputs",
    "WingPlant",
    "load_wing",
]
