"""The generalised plant of Fig. 10 with the Eq. 9 uncertainty channels pulled out.

    exogenous w = [w_Δi (4), w_Δo (5), r̂, d̂, n̂ (5)]      control u = v (3)
    outputs   z = [z_Δi (4), z_Δo (5), z_e, z_u (3), z_p (2)]   measurements y = [r, ỹ + n]

Allocation shaping: the controller acts through three directions, v_track on all flaps
1 : 1 : ½ : ½ (the paper's tracking allocation) and v_gla,3 / v_gla,4 on the outer flaps
alone; the frequency shape of their weights (weights.py) gives tracking to v_track and GLA
to the outer flaps. The designed K = B_alloc · K_v has the four flap outputs of Eq. 7.
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np

from sewt.codegen.synthesis import weights as wt
from sewt.codegen.synthesis.lti import SS
from sewt.host.wing.model import WingModel

B_ALLOC = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 1.0, 0.0], [0.5, 0.0, 1.0]])
N_UNC_IN, N_UNC_OUT = 4, 5


@dataclass
class GeneralizedPlant:
    p: SS
    nmeas: int
    ncon: int
    n_unc: int  # first n_unc inputs/outputs are the uncertainty channels
    w_names: list[str]
    z_names: list[str]
    alloc: np.ndarray  # flap commands = alloc · controller outputs (B_ALLOC here)


def _named(s: SS, inputs: list[str], outputs: list[str], name: str) -> ct.StateSpace:
    return ct.ss(s.a, s.b, s.c, s.d, inputs=inputs, outputs=outputs, name=name)


def _static(gain: np.ndarray, inputs: list[str], outputs: list[str], name: str) -> ct.StateSpace:
    g = np.atleast_2d(gain)
    return ct.ss(np.zeros((0, 0)), np.zeros((0, g.shape[1])), np.zeros((g.shape[0], 0)), g,
                 inputs=inputs, outputs=outputs, name=name)


def build(wing: WingModel, w: wt.Weights, pade_order: int = 1) -> GeneralizedPlant:
    a, b, c, d = wing.with_pade(pade_order)
    ut = [f"ut{i}" for i in range(4)]
    ua = [f"ua{i}" for i in range(4)]
    yv = [f"y{i}" for i in range(5)]
    yt = [f"yt{i}" for i in range(5)]
    ym = [f"ym{i}" for i in range(5)]
    v = [f"v{i}" for i in range(3)]
    wi = [f"wi{i}" for i in range(4)]
    wo = [f"wo{i}" for i in range(5)]
    nn = [f"n{i}" for i in range(5)]
    blocks: list[ct.StateSpace] = [
        ct.ss(a, b, c, d, inputs=[*ut, "wg"], outputs=[*yv, "p0", "p1"], name="G"),
        _static(B_ALLOC, v, ua, "alloc"),
        _static(np.array([[w.r_max_nm]]), ["rhat"], ["r"], "rscale"),
        _static(np.array([[w.gust_m_s]]), ["dhat"], ["wg"], "dscale"),
        _named(wt.w_ref(w), ["r"], ["rid"], "Wref"),
        ct.summing_junction(inputs=["rid", "-yt0"], output="e", name="err"),
        _named(wt.w_err(w), ["e"], ["ze"], "We"),
        _named(wt.w_track(w), ["v0"], ["zu0"], "Wtrack"),
        _named(wt.w_gla(w), ["v1"], ["zu1"], "Wgla3"),
        _named(wt.w_gla(w), ["v2"], ["zu2"], "Wgla4"),
        _named(wt.w_perf(w, w.perf_bending_per_nm), ["p0"], ["zp0"], "Wpb"),
        _named(wt.w_perf(w, w.perf_torsion_per_nm), ["p1"], ["zp1"], "Wpt"),
    ]
    w_in = wt.w_unc(w.unc_in_dc, w.unc_in_cross_rad_s, w.unc_in_hf)
    w_out = wt.w_unc(w.unc_out_dc, w.unc_out_cross_rad_s, w.unc_out_hf)
    noise = [w.noise_mx_nm]
    for i in range(4):
        blocks.append(_named(w_in, [wi[i]], [f"wiw{i}"], f"Wi{i}"))
        blocks.append(ct.summing_junction(inputs=[ua[i], f"wiw{i}"], output=ut[i], name=f"si{i}"))
    for j in range(5):
        blocks.append(_named(w_out, [wo[j]], [f"wow{j}"], f"Wo{j}"))
        blocks.append(ct.summing_junction(inputs=[yv[j], f"wow{j}"], output=yt[j], name=f"so{j}"))
        if j == 0:
            blocks.append(_static(np.array([[noise[j]]]), [nn[j]], [f"nw{j}"], f"Wn{j}"))
        else:
            blocks.append(_named(wt.w_noise_acc(w), [nn[j]], [f"nw{j}"], f"Wn{j}"))
        blocks.append(ct.summing_junction(inputs=[yt[j], f"nw{j}"], output=ym[j], name=f"sn{j}"))
    w_names = [*wi, *wo, "rhat", "dhat", *nn]
    z_names = [*ua, *yv, "ze", "zu0", "zu1", "zu2", "zp0", "zp1"]
    meas = ["r", *ym]
    sys = ct.interconnect(blocks, inplist=[*w_names, *v], outlist=[*z_names, *meas],
                          check_unused=False)
    p = SS(np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C), np.asarray(sys.D))
    nz = len(z_names)
    if np.any(np.abs(p.d[nz:, len(w_names):]) > 0):
        raise AssertionError("generalised plant: D22 must be zero")
    return GeneralizedPlant(p, len(meas), len(v), N_UNC_IN + N_UNC_OUT, w_names, z_names,
                            B_ALLOC)
