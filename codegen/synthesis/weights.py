"""Table 1 weights and the Eq. 9 uncertainty weights, each with its reason.

All weights are proper, stable, minimum-phase transfer functions in physical units
(N·m, m/s², rad, m/s); exogenous inputs are scaled to their expected size so that a
weighted closed-loop gain of 1 means "just meets the objective".
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from sewt.codegen.synthesis.lti import SS, series, tf_ss

HZ = 2 * math.pi


@dataclass(frozen=True)
class Weights:
    # exogenous sizes
    r_max_nm: float = 15.0          # largest commanded roll moment (scenario 1 peak ≈ 13 N·m)
    gust_m_s: float = 0.5           # harmonic gust amplitude the GLA is sized for
    noise_mx_nm: float = 0.05       # balance noise (10 counts)
    # accelerometer noise, sized up so that the tracking direction (expensive at the mode)
    # does not lean on the accelerations: inner flaps stay out of GLA even open loop
    noise_acc_m_s2: float = 1.0
    # …and larger still towards DC (bias, drift; a clamped wing has no static acceleration),
    # so that no flap follows a slow acceleration signal
    noise_acc_dc_m_s2: float = 20.0
    noise_acc_corner_rad_s: float = 1.0
    # W_ref: second-order ideal tracking response, roll-off in the 5–10 rad/s band (§5.2)
    ref_omega_rad_s: float = 10.0
    ref_zeta: float = 0.7
    # W_e: tracking error, relative to r_max: 0.5 % at DC, 2 (i.e. relaxed) above ~ω_b
    err_dc: float = 0.005
    err_hf: float = 2.0
    err_omega_rad_s: float = 4.0
    # W_u,track: the tracking direction (all flaps 1 : 1 : ½ : ½) is cheap below ~2 Hz and
    # expensive at the first bending mode, so that the inner flaps stay out of GLA
    track_dc: float = 1.0
    track_corner_rad_s: float = 15.0
    track_hf_corner_rad_s: float = 600.0
    track_mode_peak: float = 20.0      # × extra cost on the tracking direction at the first mode
    track_mode_zeta: float = 0.5       # width of that extra cost (numerator damping)
    # W_u,gla: the outer-flap GLA directions: expensive at DC (no tracking through them),
    # cheap in a band around the first bending mode, rolling off at high frequency
    gla_dc: float = 40.0
    gla_notch_zeta: float = 0.1
    gla_notch_rad_s: float = HZ * 8.5
    gla_hf_corner_rad_s: float = 400.0
    # W_p: wing-root bending and torsion, band-pass on the first bending mode
    perf_bending_per_nm: float = 1.0 / 6.0
    perf_torsion_per_nm: float = 1.0 / 3.0
    perf_omega_rad_s: float = HZ * 8.5
    perf_zeta: float = 0.35
    # Eq. 9 input (actuator) uncertainty: 10 % at DC, 100 % near 40 Hz, 200 % beyond
    unc_in_dc: float = 0.10
    unc_in_cross_rad_s: float = 250.0
    unc_in_hf: float = 2.0
    # Eq. 9 output (sensor) uncertainty: 5 % at DC, 100 % near 160 Hz
    unc_out_dc: float = 0.05
    unc_out_cross_rad_s: float = 1000.0
    unc_out_hf: float = 2.0

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def w_ref(w: Weights) -> SS:
    om, z = w.ref_omega_rad_s, w.ref_zeta
    return tf_ss([om * om], [1.0, 2 * z * om, om * om])


def w_err(w: Weights) -> SS:
    """(s/M + ω_b)/(s + ω_b A) / r_max."""
    ob = w.err_omega_rad_s
    return tf_ss([1.0 / w.err_hf / w.r_max_nm, ob / w.r_max_nm], [1.0, ob * w.err_dc])


def w_track(w: Weights) -> SS:
    c1, c2 = w.track_corner_rad_s, w.track_hf_corner_rad_s
    g = tf_ss([1.0 / c1**2, 2.0 / c1, 1.0], [1.0 / c2**2, 2.0 / c2, 1.0])
    om, zn = w.gla_notch_rad_s, w.track_mode_zeta
    peak = tf_ss([1.0, 2 * zn * om, om * om], [1.0, 2 * zn / w.track_mode_peak * om, om * om])
    g = series(g, peak)
    return SS(g.a, g.b, g.c * w.track_dc, g.d * w.track_dc)


def w_gla(w: Weights) -> SS:
    on, z = w.gla_notch_rad_s, w.gla_notch_zeta
    notch = tf_ss([1.0, 2 * z * on, on * on], [1.0, 2 * on, on * on])
    hf = tf_ss([1.0 / w.gla_hf_corner_rad_s, 1.0], [1.0 / (10 * w.gla_hf_corner_rad_s), 1.0])
    g = series(notch, hf)
    return SS(g.a, g.b, g.c * w.gla_dc, g.d * w.gla_dc)


def w_perf(w: Weights, k: float) -> SS:
    om, z = w.perf_omega_rad_s, w.perf_zeta
    return tf_ss([2 * z * om * k, 0.0], [1.0, 2 * z * om, om * om])


def w_unc(dc: float, cross: float, hf: float) -> SS:
    """(τ s + r0)/((τ/r∞) s + 1) with τ = 1/ω_cross: |W| ≈ 1 near ω_cross."""
    tau = 1.0 / cross
    return tf_ss([tau, dc], [tau / hf, 1.0])


def w_noise_acc(w: Weights) -> SS:
    """n_hf (s + ω_c n_dc/n_hf)/(s + ω_c): n_dc at DC, n_hf above ≈ ω_c n_dc/n_hf."""
    oc, hf, dc = w.noise_acc_corner_rad_s, w.noise_acc_m_s2, w.noise_acc_dc_m_s2
    return tf_ss([hf, oc * dc], [1.0, oc])
