"""Structured inner loop tuned on the whole closed loop (`sewt design --method structured`).

The H∞ designs (run.py) see the inner loop alone. With the outer loop closed the shipped H∞
controller had ±2.9 dB of simultaneous disk margin, 411 of 1080 envelope points unstable
and a gust amplification of 3.0 at 1 Hz (docs/synthesis.md): its moment loop is a high-gain
feedback loop whose sensitivity hump sits at 1–2 Hz and at 11–18 Hz. This design keeps the
feedback small everywhere except where it is needed and puts every gain in a named
parameter that is tuned against the loop `sewt analyze` flies (closed_loop.py):

    m      = (W_ref r + I(s) (W_ref r − M_x)) / g0          tracking, one command
    δ      = v_track m + v_gla F(s) (½(acc3 + acc4) + w_mx M_x)

- feed-forward: W_ref r / g0, W_ref = ω_ref² / (s² + 2ζ_ref ω_ref s + ω_ref²) (the same W_ref
  the error controller takes its ideal response from, metadata.weights), g0 = the wing's DC
  roll-moment gain of the direction v_track = (1, 1, ½, ½) (tracking on the inner flaps ≈ 2×
  the outer ones, as in the paper's Table 1 allocation);
- moment feedback: I(s) = ω_i ω_l / ((s + ε)(s + ω_l)), a (slightly leaky, ε = 0.02 rad/s:
  the design file needs a stable controller) integral of the tracking error behind a
  low-pass. The tuning drove its crossover `int_hz` to ≈ 0.001 Hz: tracking is feed-forward,
  and the outer loop's integrator (error controller) removes what the feed-forward gets
  wrong (flap effectiveness, airspeed); the path is kept for other wings;
- GLA: F(s) = [k · band-pass(f_c, ζ_b) · lead-lag(8.5 Hz, ratio) + k2 · band-pass(f_2, ζ_2)]
  · low-pass(f_lp, ζ 0.7) on the outer flaps only (v_gla = (0, 0, 1, 1)), fed by the outer
  accelerometers and a little of the measured moment. The tuned first band-pass is a narrow
  resonant filter (ζ_b 0.0077, Q ≈ 65) at the 8.5 Hz design gust: a disturbance model of the
  harmonic gust rather than a damper of the mode (8.6 Hz), so it reduces the gust moment at
  8.5 Hz by 75 % and leaves it nearly unchanged elsewhere (reduction −16 % at 8 Hz, +10 % at
  9 Hz; negative = amplified). A broad-band GLA was tried first: damping the mode over its
  whole width amplified the gust moment by ≈ 1.5 on both flanks (6.4 and 12.7 Hz), and
  above the mode the gust moment has an anti-resonance (≈ 19 Hz) where any flap motion
  changes it by a large fraction. The second band-pass (ζ_2 ≈ 99: nearly flat) is a small
  broad-band term; the low-pass keeps the GLA off the 31 Hz second bending mode.

The allocation is therefore structural (v_track, v_gla), not a result of weights. The
parameters are tuned by Nelder–Mead (`tune`) on the cost below, evaluated on the corners of
the envelope (loop_tuning.evaluate_design) and confirmed on the full grid by `sewt analyze`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
from scipy.optimize import minimize

from sewt.codegen.config import Config
from sewt.codegen.design_file import Design
from sewt.codegen.synthesis import analysis
from sewt.codegen.synthesis import loop_tuning as lt
from sewt.codegen.synthesis.generalized_plant import B_ALLOC
from sewt.codegen.synthesis.lti import SS, series, tf_ss, tustin
from sewt.codegen.synthesis.run import _shown_path
from sewt.host.wing.model import WingModel

V_TRACK = np.array([1.0, 1.0, 0.5, 0.5])
V_GLA = np.array([0.0, 0.0, 1.0, 1.0])
LEAK_RAD_S = 0.02
LP_ZETA = 0.7
LEAD_LAG_HZ = 8.5
METHOD = "structured"
MAX_REF_OMEGA = 40.0   # rad/s: W_ref no faster than this (the paper: 5–10 rad/s)
MAX_INT_LP_HZ = 4.0    # the integral path's low-pass stays below the first mode


@dataclass(frozen=True)
class StructuredParams:
    """The shipped values: `sewt design --method structured --tune-loop` (Nelder–Mead: two
    runs of 500 evaluations with the second band-pass added, then 700 from there with the
    outer poles tuned as well and the amplification target 1.10, December 2026,
    docs/synthesis.md), rounded to 4 digits (5 for the resonant centre) and re-checked."""

    int_hz: float = 0.000373     # integral crossover ω_i / 2π of the moment feedback
    int_lp_hz: float = 3.066     # low-pass in front of the integral
    gla_gain: float = -0.01331   # k [rad per m/s²]
    gla_center_hz: float = 8.48419  # band-pass centre
    gla_zeta: float = 0.007747   # band-pass damping: a narrow resonant filter (Q ≈ 65)
    gla_lp_hz: float = 33.21     # GLA low-pass (second order, ζ 0.7)
    gla_mx_weight: float = -0.02054  # w_mx [(m/s²)/(N·m)]: measured moment in the GLA signal
    gla_lead_lag: float = 0.6796  # zero/pole ratio of the lead-lag at 8.5 Hz (< 1: lag)
    ref_omega_rad_s: float = 40.0  # W_ref
    ref_zeta: float = 0.7
    # error controller at (s + a)³: k_rate 3a, k_angle 3a², k_int a³. The roll-attitude loop
    # it closes has its sensitivity hump at 1–3 Hz, which is most of the gust amplification
    # there (1.197 at 1.6 Hz with the GLA off, a = 1); a slower loop lowers it and lets the
    # roll overshoot more on a weak wing (release_overshoot_weak_deg). Tuned 0.8728, shipped
    # as 7/8: the three gains are then exact binary fractions (2.625, 2.296875, 0.669921875)
    # that an operator can type back with `sewt set`
    outer_pole_1_s: float = 0.875
    gla2_gain: float = -0.0001611  # second, broad band-pass in parallel with the first (0: none)
    gla2_center_hz: float = 23.0
    gla2_zeta: float = 98.85

    def error_gains(self) -> dict[str, float]:
        a = self.outer_pole_1_s
        return {"k_rate_1_s": 3 * a, "k_angle_1_s2": 3 * a * a, "k_int_1_s3": a ** 3}


TUNED = ("gla_gain", "gla_center_hz", "gla_zeta", "gla_lp_hz", "int_hz", "gla_mx_weight",
         "gla_lead_lag", "int_lp_hz", "ref_omega_rad_s", "gla2_gain", "gla2_center_hz",
         "gla2_zeta", "outer_pole_1_s")
# (s + 0.44)³ overshot the bank limit by 1.1° in scenario 1 (accepted: ≤ 1°); 0.55 did not
OUTER_POLE_MIN_1_S = 0.55
_SIGNED = ("gla_gain", "gla_mx_weight", "gla2_gain")


def track_gain(wing: WingModel) -> float:
    """g0: DC roll moment [N·m/rad] of the tracking direction."""
    return float(wing.dc_gain()[0, :4] @ V_TRACK)


def continuous(wing: WingModel, p: StructuredParams) -> SS:
    """K(s): inputs [r, M_x, acc1..4], outputs the four flap commands [rad]."""
    g0 = track_gain(wing)
    w, z = p.ref_omega_rad_s, p.ref_zeta
    wref = tf_ss([w * w], [1.0, 2 * z * w, w * w])
    wi, wl = 2 * math.pi * p.int_hz, 2 * math.pi * p.int_lp_hz
    integ = tf_ss([wi * wl], [1.0, wl + LEAK_RAD_S, wl * LEAK_RAD_S])
    wc, zb, wr = 2 * math.pi * p.gla_center_hz, p.gla_zeta, 2 * math.pi * p.gla_lp_hz
    gla = series(tf_ss([2 * zb * wc, 0.0], [1.0, 2 * zb * wc, wc * wc]),
                 tf_ss([wr * wr], [1.0, 2 * LP_ZETA * wr, wr * wr]))
    wz = 2 * math.pi * LEAD_LAG_HZ / math.sqrt(p.gla_lead_lag)
    wp = 2 * math.pi * LEAD_LAG_HZ * math.sqrt(p.gla_lead_lag)
    gla = series(gla, tf_ss([wp / wz, wp], [1.0, wp]))
    if p.gla2_gain:  # k F + k2 band-pass2 · low-pass, one SISO path
        w2, z2 = 2 * math.pi * p.gla2_center_hz, p.gla2_zeta
        g2 = series(tf_ss([2 * z2 * w2, 0.0], [1.0, 2 * z2 * w2, w2 * w2]),
                    tf_ss([wr * wr], [1.0, 2 * LP_ZETA * wr, wr * wr]))
        r = p.gla2_gain / p.gla_gain
        gla = SS(np.block([[gla.a, np.zeros((gla.n, g2.n))], [np.zeros((g2.n, gla.n)), g2.a]]),
                 np.vstack([gla.b, g2.b]), np.hstack([gla.c, r * g2.c]), gla.d + r * g2.d)
    n1, n2 = wref.n, integ.n
    n = n1 + n2 + gla.n
    s1, s2, s3 = slice(0, n1), slice(n1, n1 + n2), slice(n1 + n2, n)
    a, b = np.zeros((n, n)), np.zeros((n, 6))
    c, d = np.zeros((4, n)), np.zeros((4, 6))
    a[s1, s1], b[s1, 0:1] = wref.a, wref.b
    # integral of e = W_ref r − M_x (W_ref strictly proper: e = C_ref x_ref − M_x)
    a[s2, s2], a[s2, s1], b[s2, 1:2] = integ.a, integ.b @ wref.c, -integ.b
    # GLA signal ½(acc3 + acc4) + w_mx M_x
    sig = np.array([0.0, p.gla_mx_weight, 0.0, 0.0, 0.5, 0.5])
    a[s3, s3], b[s3] = gla.a, gla.b @ sig[None, :]
    m = np.zeros(n)
    m[s1], m[s2] = wref.c[0] / g0, integ.c[0] / g0
    c += np.outer(V_TRACK, m)
    cg = np.zeros(n)
    cg[s3] = p.gla_gain * gla.c[0]
    c += np.outer(V_GLA, cg)
    d += p.gla_gain * gla.d[0, 0] * np.outer(V_GLA, sig)
    return SS(a, b, c, d)


def design(wing: WingModel, p: StructuredParams, ts_s: float = 0.001, name: str = METHOD,
           extra_meta: dict[str, Any] | None = None, figures: bool = True) -> Design:
    """The design file: K(s) by Tustin at ts_s; with `figures` the metadata carries the
    inner-loop figures run.py reports for an H∞ design (μ on the H∞ design's plant)."""
    kd = tustin(continuous(wing, p), ts_s)
    meta: dict[str, Any] = {
        "method": ("structured: feed-forward W_ref r / g0, integral moment feedback, "
                   "band-pass GLA on the outer flaps; parameters tuned by Nelder-Mead on "
                   "the whole closed loop (outer loop closed, envelope corners)"),
        "synthesis_method": METHOD,
        "structured": asdict(p),
        "weights": {"ref_omega_rad_s": p.ref_omega_rad_s, "ref_zeta": p.ref_zeta},
        "loop_tuning": {"error_controller": p.error_gains()},
        "allocation_matrix": B_ALLOC.tolist(),
        "allocation": "structural: tracking 1:1:1/2:1/2, GLA on the outer flaps (0:0:1:1)",
        "order_full": kd.n, "order_reduced": kd.n,
        "plant_sha256": wing.digest(), "plant_delay_s": wing.delay_s,
        "plant_source": _shown_path(wing.source),
        "track_gain_nm_per_rad": track_gain(wing),
    }
    out = Design(name=name, a=kd.a, b=kd.b, c=kd.c, d=kd.d, ts_s=ts_s, placeholder=False,
                 description=("Structured inner loop (feed-forward + integral moment "
                              "feedback, band-pass GLA on the outer flaps), tuned on the "
                              "whole loop for the stand-in wing"),
                 metadata=meta)
    if figures:
        kc = analysis.inverse_tustin(kd)
        stable_d, rho = analysis.discrete_loop(wing, kd)
        stable_n, rho_n = analysis.discrete_loop(wing, kd, gla=False)
        meta |= {"discrete_loop_stable": stable_d, "discrete_loop_spectral_radius": rho,
                 "discrete_loop_stable_gla_off": stable_n,
                 "discrete_loop_spectral_radius_gla_off": rho_n,
                 "disk_margins_flap_inputs": analysis.disk_margins(wing, kc),
                 **analysis.allocation(wing, kc)}
        rob = lt.robustness_of(out, wing)
        rob["mu_of"] = ("this controller on the H-infinity design's generalised plant (Fig. 10 "
                        "weights, Eq. 9 uncertainty); the weights are not this design's "
                        "objectives, so mu_rp > 1 says the H-infinity weights are not met")
        rob["mu_rs_upper_bound_full_order"] = rob["mu_rs_upper_bound_discrete"]
        meta |= rob
    meta |= extra_meta or {}
    return out


def cost(o: dict[str, Any]) -> float:
    """Issue 11's targets with a little slack, as penalties (0 when every one holds), and
    small terms that prefer more margin and less amplification."""
    if o["spectral_radius"] >= 1.0 or "disk_margin_simultaneous_db" not in o:
        return 1e3
    c = 5.0 * o["envelope_unstable_points"]
    c += 1e3 * max(0.0, o["envelope_worst_spectral_radius"] - 1.0)
    c += 3.0 * max(0.0, 7.0 - o["disk_margin_simultaneous_db"])
    # the gust amplification ≤ 1.2 is measured in the SIL as well (`sewt sil 3 --gust-hz`),
    # which read 1.203 at 1.6 Hz where this sweep read 1.198: the target keeps a margin
    c += 200.0 * max(0.0, o["gla_amplification_max"] - 1.10)
    c += 300.0 * max(0.0, 0.70 - o["gla_reduction_design_hz"])
    c += 30.0 * max(0.0, o["gla_outer_flap_deg"] - 4.7)
    # scenario 3 accepts inner/outer GLA flap ≤ 0.05: the inner flaps stay out of the GLA
    c += 50.0 * max(0.0, o["gla_inner_over_outer"] - 0.03)
    c += 50.0 * max(0.0, o["stick_p_rms_error_deg_s"] - 1.0)
    c += 5.0 * max(0.0, o["stick_p_max_deg_s"] - 17.0)
    c += 5.0 * max(0.0, o["release_overshoot_weak_deg"] - 6.5)
    c += 2.0 * o["gla_amplification_max"]
    c += 0.05 * max(0.0, 12.0 - o["disk_margin_simultaneous_db"])
    return float(c)


def tune(cfg: Config, wing: WingModel, path: str, start: StructuredParams | None = None,
         max_evaluations: int = 400,
         on_evaluation: Callable[[int], None] | None = None) -> lt.TuningResult:
    """Nelder–Mead on `TUNED` (log of the positive ones, plain for the signed ones);
    `on_evaluation(n)` after each of the closed-loop evaluations (progress)."""
    t0 = time.perf_counter()
    start = start or StructuredParams()
    best: dict[str, Any] = {"cost": math.inf, "params": start, "figures": {}}

    def params_of(x: np.ndarray) -> StructuredParams:
        vals = {k: (float(v) if k in _SIGNED else math.exp(float(v)))
                for k, v in zip(TUNED, x, strict=True)}
        return replace(start, **vals)

    count = lt.EvaluationCounter(on_evaluation)

    def f(x: np.ndarray) -> float:
        count()
        p = params_of(x)
        # bounds: W_ref not far above the paper's band, the integral's low-pass below the
        # mode (else the inner flaps join the GLA, which scenario 3 rejects)
        if (p.gla_zeta > 2.0 or p.gla_lp_hz > 200.0 or p.ref_omega_rad_s > MAX_REF_OMEGA
                or p.int_lp_hz > MAX_INT_LP_HZ or p.outer_pole_1_s < OUTER_POLE_MIN_1_S):
            return 1e4
        try:
            d = design(wing, p, cfg.timing.ts_s, figures=False)
            o = lt.evaluate_design(cfg, d, wing, p.error_gains(), path)
        except (np.linalg.LinAlgError, ValueError):
            return 1e4
        c = cost(o)
        if c < best["cost"]:
            best.update(cost=c, params=p, figures=o)
        return c

    x0 = np.array([getattr(start, k) if k in _SIGNED else math.log(getattr(start, k))
                   for k in TUNED])
    step = np.array([0.3 * abs(x) if k in _SIGNED else 0.3 for k, x in zip(TUNED, x0,
                                                                           strict=True)])
    simplex = np.array([x0] + [x0 + s * e for s, e in zip(step, np.eye(len(TUNED)),
                                                            strict=True)])
    res = minimize(f, x0, method="Nelder-Mead",
                   options={"maxfev": max_evaluations, "initial_simplex": simplex,
                            "xatol": 0.005, "fatol": 0.005})
    return lt.TuningResult(best["params"], best["cost"], best["figures"], int(res.nfev),
                           time.perf_counter() - t0)
