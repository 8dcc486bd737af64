"""The Fig. 10 plant without a built-in allocation (issue 11): the controller commands the
four flaps and the frequency shape of each flap's weight decides which flap does what.

    exogenous w = [w_Δi (4), w_Δo (5), r̂, d̂, d̂_M, n̂ (5), (w_gm (4))]   control u (4 flaps)
    outputs   z = [z_Δi (4), z_Δo (5), z_e, z_u (4), z_p (2), (z_gm (4))]
    measurements y = [r, ỹ + n]

Against generalized_plant.py (the shipped default's plant, fixed 1 : 1 : ½ : ½ tracking
direction): per-flap weights W_u,i (inner flaps cheaper below the first mode → tracking
≈ 2 : 1, outer flaps cheaper at it → GLA); a roll-moment disturbance d̂_M at the balance
that, with W_e, bounds the moment loop's sensitivity; wing-root weights relative to the
wing's own gust response (1 / (target ratio × |open loop| × gust), fitted stable minimum
phase), so γ ≤ 1 means "closed/open ≤ target" at every frequency of the band; optionally
α (S_i − I/2) at the flap inputs (simultaneous disk margin).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np

from sewt.codegen.synthesis import weights as wt
from sewt.codegen.synthesis.fit import fit_magnitude
from sewt.codegen.synthesis.generalized_plant import (
    N_UNC_IN,
    N_UNC_OUT,
    GeneralizedPlant,
    _named,
    _static,
)
from sewt.codegen.synthesis.lti import SS, series, tf_ss
from sewt.host.wing.model import WingModel

HZ = 2 * math.pi


@dataclass(frozen=True)
class FreeWeights(wt.Weights):
    # W_e relaxed to 1.2 (not 2) above ω_b: with d̂_M of the size of r, |S_o| ≤ 1.2 γ
    err_hf: float = 1.2
    dist_mx_nm: float = 15.0
    # W_u,i per flap: dc · mode filter · high-frequency rise
    flap_dc_inner: float = 1.0
    flap_dc_outer: float = 1.6      # outer flaps ≈ 1.25 × more effective: ≈ 2 : 1 tracking
    flap_mode_factor_inner: float = 20.0
    flap_mode_factor_outer: float = 0.1
    flap_mode_zeta: float = 0.5
    flap_hf_corner_rad_s: float = 150.0
    flap_hf_ceiling: float = 100.0
    # wing-root moments relative to the open-loop gust response
    gla_ratio_cap: float = 1.0
    gla_ratio_mode: float = 0.3
    gla_dip_zeta: float = 0.35
    torsion_ratio_cap: float = 1.1
    perf_band_hz: float = 25.0
    perf_lf_hz: float = 3.0          # slow moments are the tracking's (M_x = −M_WR,x)
    perf_fit_order_bending: int = 6
    perf_fit_order_torsion: int = 4
    # simultaneous disk-margin channel α (S_i − I/2); 0 = off (as one H∞ channel it couples
    # into every other objective: see docs/synthesis.md)
    gm_disk_alpha: float = 0.0


def w_flap(w: FreeWeights, inner: bool) -> SS:
    dc = w.flap_dc_inner if inner else w.flap_dc_outer
    factor = w.flap_mode_factor_inner if inner else w.flap_mode_factor_outer
    om = w.perf_omega_rad_s
    zn = w.flap_mode_zeta if factor >= 1 else w.flap_mode_zeta * factor
    zd = w.flap_mode_zeta / factor if factor >= 1 else w.flap_mode_zeta
    mode = tf_ss([1.0, 2 * zn * om, om * om], [1.0, 2 * zd * om, om * om])
    c1 = w.flap_hf_corner_rad_s
    c2 = c1 * math.sqrt(w.flap_hf_ceiling)
    hf = tf_ss([1.0 / c1**2, 2.0 / c1, 1.0], [1.0 / c2**2, 2.0 / c2, 1.0])
    g = series(mode, hf)
    return SS(g.a, g.b, g.c * dc, g.d * dc)


def perf_target(w: FreeWeights, omega: np.ndarray, bending: bool) -> np.ndarray:
    """Allowed closed/open ratio of the wing-root moment at each frequency."""
    relax = 1.0 + (omega / (HZ * w.perf_band_hz)) ** 4 + (HZ * w.perf_lf_hz / omega) ** 2
    if not bending:
        return w.torsion_ratio_cap * relax
    s, om, z = 1j * omega, w.perf_omega_rad_s, w.gla_dip_zeta
    depth = w.gla_ratio_mode / w.gla_ratio_cap
    dip = np.abs((s * s + 2 * depth * z * om * s + om * om) / (s * s + 2 * z * om * s + om * om))
    return w.gla_ratio_cap * dip * relax


def w_perf(w: FreeWeights, wing: WingModel, bending: bool) -> SS:
    omega = HZ * np.logspace(math.log10(0.2), math.log10(40.0), 120)
    open_loop = np.abs(wing.freqresp(omega)[:, 5 if bending else 6, 4])
    mag = 1.0 / (perf_target(w, omega, bending) * open_loop * w.gust_m_s)
    order = w.perf_fit_order_bending if bending else w.perf_fit_order_torsion
    return fit_magnitude(omega, mag, order).ss


def build(wing: WingModel, w: FreeWeights, pade_order: int = 1) -> GeneralizedPlant:
    a, b, c, d = wing.with_pade(pade_order)
    uc = [f"u{i}" for i in range(4)]
    ut = [f"ut{i}" for i in range(4)]
    ua = [f"ua{i}" for i in range(4)]
    yv = [f"y{i}" for i in range(5)]
    yt = [f"yt{i}" for i in range(5)]
    ym = [f"ym{i}" for i in range(5)]
    wi = [f"wi{i}" for i in range(4)]
    wo = [f"wo{i}" for i in range(5)]
    nn = [f"n{i}" for i in range(5)]
    gm = [f"wgm{i}" for i in range(4)]
    blocks: list[ct.StateSpace] = [
        _static(np.eye(4), uc, ua, "flaps"),
        ct.ss(a, b, c, d, inputs=[*ut, "wg"], outputs=["y0w", *yv[1:], "p0", "p1"], name="G"),
        _static(np.array([[w.r_max_nm]]), ["rhat"], ["r"], "rscale"),
        _static(np.array([[w.gust_m_s]]), ["dhat"], ["wg"], "dscale"),
        _static(np.array([[w.dist_mx_nm]]), ["dmhat"], ["dm"], "dmscale"),
        ct.summing_junction(inputs=["y0w", "dm"], output=yv[0], name="mxdist"),
        _named(wt.w_ref(w), ["r"], ["rid"], "Wref"),
        ct.summing_junction(inputs=["rid", "-yt0"], output="e", name="err"),
        _named(wt.w_err(w), ["e"], ["ze"], "We"),
        _named(w_perf(w, wing, bending=True), ["p0"], ["zp0"], "Wpb"),
        _named(w_perf(w, wing, bending=False), ["p1"], ["zp1"], "Wpt"),
    ]
    w_in = wt.w_unc(w.unc_in_dc, w.unc_in_cross_rad_s, w.unc_in_hf)
    w_out = wt.w_unc(w.unc_out_dc, w.unc_out_cross_rad_s, w.unc_out_hf)
    for i in range(4):
        blocks.append(_named(w_flap(w, inner=i < 2), [ua[i]], [f"zu{i}"], f"Wu{i}"))
        blocks.append(_named(w_in, [wi[i]], [f"wiw{i}"], f"Wi{i}"))
        blocks.append(ct.summing_junction(inputs=[ua[i], f"wiw{i}", gm[i]], output=ut[i],
                                          name=f"si{i}"))
        blocks.append(_static(w.gm_disk_alpha * np.array([[1.0, 0.5]]), [ua[i], gm[i]],
                              [f"zgm{i}"], f"Wgm{i}"))
    for j in range(5):
        blocks.append(_named(w_out, [wo[j]], [f"wow{j}"], f"Wo{j}"))
        blocks.append(ct.summing_junction(inputs=[yv[j], f"wow{j}"], output=yt[j], name=f"so{j}"))
        noise = (_static(np.array([[w.noise_mx_nm]]), [nn[j]], [f"nw{j}"], f"Wn{j}") if j == 0
                 else _named(wt.w_noise_acc(w), [nn[j]], [f"nw{j}"], f"Wn{j}"))
        blocks.append(noise)
        blocks.append(ct.summing_junction(inputs=[yt[j], f"nw{j}"], output=ym[j], name=f"sn{j}"))
    w_names = [*wi, *wo, "rhat", "dhat", "dmhat", *nn]
    z_names = [*ua, *yv, "ze", "zu0", "zu1", "zu2", "zu3", "zp0", "zp1"]
    if w.gm_disk_alpha > 0:
        w_names += gm
        z_names += [f"zgm{i}" for i in range(4)]
    meas = ["r", *ym]
    sys = ct.interconnect(blocks, inplist=[*w_names, *uc], outlist=[*z_names, *meas],
                          check_unused=False)
    p = SS(np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C), np.asarray(sys.D))
    if np.any(np.abs(p.d[len(z_names):, len(w_names):]) > 0):
        raise AssertionError("generalised plant: D22 must be zero")
    return GeneralizedPlant(p, len(meas), len(uc), N_UNC_IN + N_UNC_OUT, w_names, z_names,
                            np.eye(4))
