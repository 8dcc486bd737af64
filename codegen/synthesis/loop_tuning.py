"""Whole-loop tuning of a synthesised inner loop (issue 11): a few structured parameters
tuned by Nelder–Mead against the closed loop `sewt analyze` flies (closed_loop.py), with the
outer loop closed.

The H∞ step sees the inner loop alone; the outer loop's crossover, the moment loop's
sensitivity hump and the wing away from its nominal point are invisible to it (with the
outer loop closed the shipped H∞ design had ±2.9 dB and 411 unstable envelope points).
Four parameters act on what the H∞ weights cannot reach:

- `outer_pole_1_s` = a: the error controller's poles at (s + a)³ (k_rate = 3a, k_angle = 3a²,
  k_int = a³). A slower outer loop keeps its crossover away from the flap-input margin and
  from the 1–2 Hz gust band;
- `mx_dc_scale`, `mx_corner_hz`: the controller's measured-moment input (M_x feedback)
  passes (s + c ω_m)/(s + ω_m): gain c below ω_m, 1 above. It lowers the slow moment
  loop's gain (its crossover, hence its sensitivity hump at 1–5 Hz, the gust
  amplification, and the slow instability at low airspeed / low effectiveness) and leaves
  the moment feedback at the first bending mode (GLA) as synthesised;
- `gla_scale`: scales the acceleration (GLA) inputs: reduction at 8.5 Hz against flap size;
- `gla_band_zeta` (optional): each acceleration input passes the band-pass
  2ζω s/(s² + 2ζω s + ω²) at the first bending mode (unit gain, zero phase there), so the
  synthesised GLA path acts only in a band around 8.5 Hz;
- `rolloff_hz`: a second-order low-pass (ζ 0.7) on each flap command: the 32 Hz second
  bending mode that goes unstable at high flap gain (40 m/s, effectiveness ×2).

The allocation (which flap does what) is the synthesised controller's: every flap gets the
same scales and filter. The objective is evaluated on the corners of the envelope
(2⁵ = 32 wings) and confirmed on the full grid by `sewt analyze`. Everything is
deterministic: the same design, wing and start give the same tuned design.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
from scipy.optimize import minimize

from sewt.codegen.chain import build_definitions
from sewt.codegen.config import Config
from sewt.codegen.design_file import Design
from sewt.codegen.synthesis import closed_loop as cl
from sewt.codegen.synthesis import loop_analysis as la
from sewt.codegen.synthesis.lti import SS, tf_ss, tustin
from sewt.host.wing.model import WingModel

CORNERS = la.Envelope(airspeed_m_s=(20.0, 40.0), flap_effectiveness=(0.5, 2.0),
                      bending_frequency_factor=(0.8, 1.2), damping_factor=(0.0, 2.0),
                      delay_s=(0.001, 0.005))
ROLLOFF_ZETA = 0.7
MAX_EVALUATIONS = 30
# slower outer poles left scenario 1 at Φ 36.3° (not 35 ± 0.5°) 12 s after the release and
# scenario 2's largest rate error at 9.1 °/s (> 7.5) with (s + 0.26)³: a bound, not a cost
OUTER_POLE_MIN_1_S = 0.5
_TRIM: dict[str, np.ndarray] = {}  # the last trim state: the next candidate's first guess


@dataclass(frozen=True)
class LoopParams:
    # the start of the tuning that made the shipped default
    # (from the best of a run from (s + 0.25)³, c 0.8 at 3 Hz, GLA ×0.5, 120 Hz, band ζ 0.45
    # without the outer-pole bound: moved to the bound, moment feedback unscaled)
    outer_pole_1_s: float = 0.5
    mx_dc_scale: float = 1.0
    mx_corner_hz: float = 2.51
    gla_scale: float = 0.41
    rolloff_hz: float = 171.2
    gla_band_zeta: float = 0.642  # 0: no band-pass on the accelerations

    def names(self) -> tuple[str, ...]:
        return NAMES + (("gla_band_zeta",) if self.gla_band_zeta > 0 else ())

    def error_gains(self) -> dict[str, float]:
        a = self.outer_pole_1_s
        return {"k_rate_1_s": 3 * a, "k_angle_1_s2": 3 * a * a, "k_int_1_s3": a ** 3}


NAMES = ("outer_pole_1_s", "mx_dc_scale", "mx_corner_hz", "gla_scale", "rolloff_hz")


def _input_filter(k: SS, j: int, f: SS) -> SS:
    """k with the SISO filter f (discrete, same step) in front of its input j."""
    n, nf = k.a.shape[0], f.a.shape[0]
    a = np.zeros((n + nf, n + nf))
    b = np.zeros((n + nf, k.b.shape[1]))
    a[:n, :n], a[:n, n:], a[n:, n:] = k.a, k.b[:, j:j + 1] @ f.c, f.a
    b[:n], b[n:, j:j + 1] = k.b, f.b
    b[:n, j] = k.b[:, j] * f.d[0, 0]
    c = np.hstack([k.c, k.d[:, j:j + 1] @ f.c])
    d = k.d.copy()
    d[:, j] = k.d[:, j] * f.d[0, 0]
    return SS(a, b, c, d, k.dt)


def _output_filters(k: SS, f: SS) -> SS:
    """k with the SISO filter f after each of its outputs."""
    n, nf, ni, no = k.a.shape[0], f.a.shape[0], k.b.shape[1], k.c.shape[0]
    a = np.zeros((n + no * nf, n + no * nf))
    b = np.zeros((n + no * nf, ni))
    c = np.zeros((no, n + no * nf))
    d = np.zeros((no, ni))
    a[:n, :n], b[:n] = k.a, k.b
    for i in range(no):
        s = slice(n + i * nf, n + (i + 1) * nf)
        a[s, :n], a[s, s], b[s] = f.b @ k.c[i:i + 1], f.a, f.b @ k.d[i:i + 1]
        c[i, :n], c[i, s], d[i] = f.d[0, 0] * k.c[i], f.c[0], f.d[0, 0] * k.d[i]
    return SS(a, b, c, d, k.dt)


def apply(design: Design, prm: LoopParams) -> Design:
    """The design with the moment input shaped, the acceleration inputs scaled and each
    flap command low-passed (filters appended to the controller's state, Tustin at Ts)."""
    ts = design.ts_s
    b, d = design.b.copy(), design.d.copy()
    b[:, 2:] *= prm.gla_scale
    d[:, 2:] *= prm.gla_scale
    k = SS(design.a, b, design.c, d, ts)
    if prm.gla_band_zeta > 0:
        wb, zb = 2 * math.pi * la.GLA_DESIGN_HZ, prm.gla_band_zeta
        band = tustin(tf_ss([2 * zb * wb, 0.0], [1.0, 2 * zb * wb, wb * wb]), ts)
        for j in range(2, k.b.shape[1]):
            k = _input_filter(k, j, band)
    wm = 2 * math.pi * prm.mx_corner_hz
    k = _input_filter(k, 1, tustin(tf_ss([1.0, prm.mx_dc_scale * wm], [1.0, wm]), ts))
    w = 2 * math.pi * prm.rolloff_hz
    k = _output_filters(k, tustin(tf_ss([w * w], [1.0, 2 * ROLLOFF_ZETA * w, w * w]), ts))
    meta = dict(design.metadata) | {"loop_tuning": asdict(prm) | {
        "error_controller": prm.error_gains(), "rolloff_zeta": ROLLOFF_ZETA}}
    return Design(name=design.name, a=k.a, b=k.b, c=k.c, d=k.d, ts_s=ts,
                  placeholder=False, description=design.description,
                  gla_inputs=list(design.gla_inputs), metadata=meta)


def config_for(cfg: Config, design_path: str, prm: LoopParams) -> Config:
    return cfg.model_copy(update={
        "inner_loop": cfg.inner_loop.model_copy(update={"design_file": design_path}),
        "error_controller": cfg.error_controller.model_copy(update=prm.error_gains())})


def allocation_figures(lin: cl.ChainLin, lw: cl.LiftedWing, ts_s: float,
                       gust_m_s: float = 0.5) -> dict[str, float]:
    """Outer-flap GLA amplitude [°] for the design gust at 8.5 Hz, inner over outer GLA
    flap amplitude, and the stick's inner over outer flap ratio at 0.1 Hz (tracking)."""
    loop = cl.close(lin, lw)
    gf = loop.freqresp(np.array([la.HZ * la.GLA_DESIGN_HZ]), ts_s, cl.Loop.Z_FLAP,
                       [cl.Loop.W_GUST])[0][:, 0] * gust_m_s
    deg = np.degrees(np.abs(gf))
    st = loop.freqresp(np.array([la.HZ * 0.1]), ts_s, cl.Loop.Z_FLAP,
                       [cl.Loop.W_STICK])[0][:, 0]
    return {"gla_outer_flap_deg": float(max(deg[2:])),
            "gla_inner_over_outer": float(max(deg[:2]) / max(deg[2:])),
            "track_inner_over_outer": float(np.linalg.norm(st[:2]) / np.linalg.norm(st[2:]))}


def evaluate(cfg: Config, design: Design, wing: WingModel, prm: LoopParams, path: str,
             env: la.Envelope = CORNERS) -> dict[str, Any]:
    return evaluate_design(cfg, apply(design, prm), wing, prm.error_gains(), path, env)


def evaluate_design(cfg: Config, design: Design, wing: WingModel, gains: dict[str, float],
                    path: str, env: la.Envelope = CORNERS) -> dict[str, Any]:
    """The tuning objective's figures for a final design and error-controller gains."""
    design.save(path)
    cfg = cfg.model_copy(update={
        "inner_loop": cfg.inner_loop.model_copy(update={"design_file": path}),
        "error_controller": cfg.error_controller.model_copy(update=gains)})
    defs = build_definitions(cfg)
    ts = cfg.timing.ts_s
    lin = cl.linearize_chain(defs, x_guess=_TRIM.get("x"))
    _TRIM["x"] = lin.x_trim
    lw = cl.lift_wing(wing, ts)
    out: dict[str, Any] = {"spectral_radius": cl.close(lin, lw).spectral_radius()}
    if out["spectral_radius"] < 1.0:
        out |= la.disk_margins(lin, lw, ts, la.margin_grid(ts, 150))
        out |= la.gla_sweep(lin, lw, ts, n=60)
        out |= allocation_figures(lin, lw, ts)
        out |= stick_figures(cl.close(lin, lw), ts)
        out |= release_overshoot(cl.close(lin, lw, flap_gain=WEAK_FLAPS), ts)
    out |= la.envelope(lin, wing, ts, env)
    return out


def stick_figures(loop: cl.Loop, ts_s: float, rate_deg_s: float = 15.0) -> dict[str, float]:
    """The linear loop's roll rate for the stick ramped to `rate_deg_s` in 0.5 s (the
    reference model's acceleration limit, inactive in the linearisation, is about that):
    its peak and its RMS deviation from the stick rate over 1–11 s after the ramp. The
    margins and the gust sweep do not see a slow moment loop that lets the outer loop
    overshoot (scenario 1: Φ 68°, p 24 °/s); this does."""
    n = round(12.0 / ts_s)
    t = np.arange(n) * ts_s
    w = np.zeros((n, loop.b.shape[1]))
    w[:, cl.Loop.W_STICK] = np.clip((t - 1.0) / 0.5, 0.0, 1.0) * math.radians(rate_deg_s)
    p = np.degrees(cl.simulate(loop, w)[:, cl.Loop.Z_P])
    late = t >= 2.0
    return {"stick_p_max_deg_s": float(p.max()),
            "stick_p_rms_error_deg_s": float(np.sqrt(np.mean((p[late] - rate_deg_s) ** 2)))}


WEAK_FLAPS = 0.5  # the envelope's weakest flaps (also ≈ the shipped wing at 20 m/s)


def release_overshoot(loop: cl.Loop, ts_s: float, rate_deg_s: float = 15.0,
                      hold_s: float = 4.0) -> dict[str, float]:
    """Φ past its value at the stick's release (the stick at `rate_deg_s` for `hold_s`, then
    centred), for a loop closed with weak flaps: the linear view of scenario 1 on a weak
    wing, where the roll overshoots the angle it was released at (the SIL's bank-limit
    overshoot at 20 m/s or ×0.5 effectiveness: 5–7°). A slower outer loop lowers the gust
    amplification at 1–3 Hz and raises this; the nominal figures see neither."""
    n = round((1.0 + hold_s + 7.0) / ts_s)
    t = np.arange(n) * ts_s
    w = np.zeros((n, loop.b.shape[1]))
    w[:, cl.Loop.W_STICK] = np.where((t >= 1.0) & (t < 1.0 + hold_s),
                                     math.radians(rate_deg_s), 0.0)
    phi = np.degrees(cl.simulate(loop, w)[:, cl.Loop.Z_PHI])
    k = round((1.0 + hold_s) / ts_s)
    return {"release_overshoot_weak_deg": float(phi[k:].max() - phi[k - 1])}


def cost(o: dict[str, Any]) -> float:
    """Issue 11's targets with a little slack, as penalties; 0 when every one holds."""
    if o["spectral_radius"] >= 1.0:
        return 1e3 + 1e3 * o["spectral_radius"]
    c = 5.0 * o["envelope_unstable_points"]
    c += 1e3 * max(0.0, o["envelope_worst_spectral_radius"] - 0.99995)
    c += 3.0 * max(0.0, 6.5 - o["disk_margin_simultaneous_db"])
    c += 20.0 * max(0.0, o["gla_amplification_max"] - 1.15)
    # the 8.5 Hz reduction is scenario 3's acceptance (≥ 0.66): nearly a constraint
    c += 300.0 * max(0.0, 0.68 - o["gla_reduction_design_hz"])
    c += 1.0 * max(0.0, o["torsion_change_design_hz"] - 0.2)
    c += 10.0 * max(0.0, o["gla_outer_flap_deg"] - 6.5)
    c += 50.0 * max(0.0, o["gla_inner_over_outer"] - 0.04)
    c += 10.0 * abs(math.log(o["track_inner_over_outer"] / 2.0))
    # the shipped H∞ design with (s + 1)³ (scenario 1 accepted): 18.8 °/s, 0.93 °/s RMS
    # (s + 0.5)³ with 0.87 × the moment feedback below 2.5 Hz: 1.23 °/s RMS, and scenario 2's
    # largest rate error 8.3 °/s (> 7.5): the tracking is nearly a constraint as well
    c += 50.0 * max(0.0, o["stick_p_rms_error_deg_s"] - 1.0)
    c += 5.0 * max(0.0, o["stick_p_max_deg_s"] - 19.0)
    return float(c)


@dataclass
class TuningResult:
    params: LoopParams
    cost: float
    figures: dict[str, Any]
    evaluations: int
    time_s: float


class EvaluationCounter:
    """Counts a tuning's closed-loop evaluations and reports each (`sewt design` progress)."""

    def __init__(self, on_evaluation: Callable[[int], None] | None) -> None:
        self.n, self.on_evaluation = 0, on_evaluation

    def __call__(self) -> None:
        self.n += 1
        if self.on_evaluation is not None:
            self.on_evaluation(self.n)


def tune(cfg: Config, design: Design, wing: WingModel, path: str,
         start: LoopParams | None = None, max_evaluations: int = MAX_EVALUATIONS,
         on_evaluation: Callable[[int], None] | None = None) -> TuningResult:
    """Nelder–Mead on the log of the four parameters from `start`; `on_evaluation(n)` after
    each of the closed-loop evaluations (progress)."""
    t0 = time.perf_counter()
    start = start or LoopParams()
    best: dict[str, Any] = {"cost": math.inf}

    names = start.names()

    def params_of(x: np.ndarray) -> LoopParams:
        prm = replace(start, **{k: float(math.exp(v)) for k, v in zip(names, x, strict=True)})
        return replace(prm, outer_pole_1_s=max(prm.outer_pole_1_s, OUTER_POLE_MIN_1_S))

    count = EvaluationCounter(on_evaluation)

    def f(x: np.ndarray) -> float:
        count()
        prm = params_of(x)
        try:
            o = evaluate(cfg, design, wing, prm, path)
            c = cost(o)
        except (np.linalg.LinAlgError, ValueError):
            return 1e4
        if c < best["cost"]:
            best.update(cost=c, params=prm, figures=o)
        return c

    x0 = np.log([getattr(start, k) for k in names])
    simplex = np.array([x0] + [x0 + 0.4 * e for e in np.eye(len(names))])
    res = minimize(f, x0, method="Nelder-Mead",
                   options={"maxfev": max_evaluations, "initial_simplex": simplex,
                            "xatol": 0.01, "fatol": 0.01})
    return TuningResult(best["params"], best["cost"], best["figures"], int(res.nfev),
                        time.perf_counter() - t0)


def tuned_params_of(design: Design) -> LoopParams | None:
    meta = design.metadata.get("loop_tuning")
    if not meta:
        return None
    return replace(LoopParams(), **{k: float(meta[k]) for k in (*NAMES, "gla_band_zeta")
                                    if k in meta})


def tuned_design(base: Design, res: TuningResult, name: str, base_label: str,
                 wing: WingModel) -> Design:
    """The design file `sewt design --tune-loop` writes: the base with the tuned parameters
    applied, the tuning's record in metadata.loop_tuning."""
    design = apply(base, res.params)
    design.name = name
    design.description = (base.description + "; whole-loop tuned (outer-loop poles, moment "
                          "and GLA input shaping, flap roll-off) with the outer loop closed")
    design.metadata["loop_tuning"] |= {
        "base_design": base_label, "base_design_sha256": base.sha256,
        "evaluations": res.evaluations, "cost": res.cost, "time_s": round(res.time_s, 1),
        "corner_figures": {k: v for k, v in res.figures.items()
                           if not isinstance(v, (list, dict))}}
    design.metadata["synthesis_time_s"] = round(
        float(base.metadata.get("synthesis_time_s", 0.0)) + res.time_s, 1)
    design.metadata |= robustness_of(design, wing)
    return design


def robustness_of(design: Design, wing: WingModel) -> dict[str, Any]:
    """μ bounds of the tuned controller on the plant of the H∞ design it came from (fixed
    allocation: K = B_ALLOC K_v, so K_v = B_ALLOC⁺ K exactly; the roll-off is the same on
    every flap and commutes with B_ALLOC): robust stability (Eq. 9) and robust performance."""
    from sewt.codegen.synthesis import analysis
    from sewt.codegen.synthesis import generalized_plant as gp
    from sewt.codegen.synthesis.weights import Weights

    alloc = np.asarray(design.metadata.get("allocation_matrix", gp.B_ALLOC))
    g = gp.build(wing, Weights()) if alloc.shape[1] < 4 else None
    if g is None:
        return {}
    back = np.linalg.pinv(alloc)
    kd_v = SS(design.a, design.b, back @ design.c, back @ design.d, design.ts_s)
    kc = analysis.inverse_tustin(kd_v)
    mu_rs, w_rs, _ = analysis.rs_mu(g, kc, analysis.OMEGA)
    mu_rp, w_rp = analysis.rp_mu(g, kc, analysis.OMEGA[::3])
    return {"mu_rs_upper_bound_discrete": mu_rs, "mu_rs_peak_frequency_rad_s": w_rs,
            "robustly_stable": bool(mu_rs < 1.0), "mu_rp_upper_bound": mu_rp,
            "mu_rp_upper": mu_rp, "mu_rp_peak_frequency_rad_s": w_rp,
            "robust_performance": bool(mu_rp < 1.0),
            "mu_of": "the tuned controller (roll-off and input shaping included) on the H∞ "
                     "design's generalised plant"}
