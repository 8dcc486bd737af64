"""`sewt design`: wing → generalised plant → H∞ (or D-K) → checks → reduction → Tustin →
discrete re-check with the delay → design file (codegen/design_file.py format)."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import control as ct
import numpy as np

from sewt.codegen.design_file import Design
from sewt.codegen.synthesis import analysis, dk, free_allocation, hinf, robust
from sewt.codegen.synthesis import generalized_plant as gp
from sewt.codegen.synthesis.lti import SS, lft_lower, tustin
from sewt.codegen.synthesis.weights import Weights
from sewt.host.wing.model import WingModel
from sewt.paths import ROOT

METHOD_HINF = "hinf"
METHOD_MU = "mu"
METHODS = (METHOD_HINF, METHOD_MU)
WEIGHTS_FIG10 = "fig10"  # Weights(): the Fig. 10 plant of the H∞ design (allocation matrix)
WEIGHTS_FREE = "free"    # FreeWeights(): free_allocation.py, four flap commands
WEIGHT_SETS = (WEIGHTS_FIG10, WEIGHTS_FREE)
DK_FROM_HINF = "hinf"      # D-K iteration 0: the H∞ controller of the nominal plant
DK_FROM_IDENTITY = "identity"  # D-K iteration 0: H∞ on the whole plant, D = I
DK_BOTH = "both"
DK_STARTS = (DK_FROM_HINF, DK_FROM_IDENTITY, DK_BOTH)


def weights_of(name: str) -> Weights:
    if name == WEIGHTS_FIG10:
        return Weights()
    if name == WEIGHTS_FREE:
        return free_allocation.FreeWeights()
    raise ValueError(f"weights {name!r}: expected one of {WEIGHT_SETS}")


def _shown_path(source: str) -> str:
    """Paths inside the sewt tree are written relative to it (no machine paths in designs)."""
    try:
        return Path(source).resolve().relative_to(ROOT).as_posix()
    except ValueError:
        return source


@dataclass
class SynthesisReport:
    design: Design
    summary: dict[str, Any] = field(default_factory=dict)


def nominal_plant(g: gp.GeneralizedPlant) -> SS:
    """The generalised plant without the uncertainty channels (performance channels only)."""
    p, nu = g.p, g.n_unc
    nw, nz = p.shape[1] - g.ncon, p.shape[0] - g.nmeas
    kw = list(range(nu, nw)) + list(range(nw, nw + g.ncon))
    kz = list(range(nu, nz)) + list(range(nz, nz + g.nmeas))
    return SS(p.a, p.b[:, kw], p.c[kz], p.d[np.ix_(kz, kw)])


def allocate(kv: SS, alloc: np.ndarray = gp.B_ALLOC) -> SS:
    """K = alloc · K_v: controller outputs → four flap commands (identity for a plant
    without a built-in allocation)."""
    return SS(kv.a, kv.b, alloc @ kv.c, alloc @ kv.d, kv.dt)


def build_plant(wing: WingModel, w: Weights) -> gp.GeneralizedPlant:
    if isinstance(w, free_allocation.FreeWeights):
        return free_allocation.build(wing, w)
    return gp.build(wing, w)


def reduce(kv: SS, g: gp.GeneralizedPlant, tol: float = 1e-5, max_order: int | None = None,
           ) -> tuple[SS, list[float]]:
    """Balanced truncation (control.balred); the smallest order whose Hankel singular values
    beyond it sum below `tol` × the largest and whose loop is still stable."""
    sys = ct.ss(kv.a, kv.b, kv.c, kv.d)
    if np.max(np.linalg.eigvals(kv.a).real) >= 0:
        raise RuntimeError("controller has unstable poles: balanced truncation needs a stable K")
    hsv = np.sort(np.real(np.asarray(ct.hsvd(sys))))[::-1]
    tail = np.cumsum(hsv[::-1])[::-1]
    order = int(np.argmax(tail < tol * hsv[0])) if np.any(tail < tol * hsv[0]) else len(hsv)
    if max_order is not None:
        order = min(order, max_order)
    for n in range(max(order, 1), len(hsv) + 1):
        red = ct.balred(sys, n, method="truncate")
        kr = SS(np.asarray(red.A), np.asarray(red.B), np.asarray(red.C), np.asarray(red.D))
        _, _, ok = analysis.rs_mu(g, kr, np.logspace(-1, 3, 8))
        if ok:
            return kr, hsv.tolist()
    return kv, hsv.tolist()


def synthesize(wing: WingModel, weights: Weights | None = None, ts_s: float = 0.001,
               method: str = METHOD_HINF, dk_iterations: int = 3, name: str = "robust",
               dk_grid: np.ndarray | None = None, dk_start: str = "both",
               gamma_margin: float = 1.1, reduce_tol: float = 1e-5,
               max_order: int | None = None, mu_grid: np.ndarray | None = None,
               on_dk_step: Callable[[int], None] | None = None) -> SynthesisReport:
    """`on_dk_step(n)`: the n-th D-K iteration done, over every start (--method mu)."""
    t0 = time.perf_counter()
    w = weights or Weights()
    g = build_plant(wing, w)
    grid = np.logspace(-2, 4, 200)
    nmeas = g.nmeas
    extra: dict[str, Any] = {}
    if method == METHOD_MU:
        # two starts, the lower peak wins: the H∞ design on the same plant (performance
        # channels only; D-K keeps a controller only if it lowers its μ_RP, so the result is
        # never worse than H∞) and D = I (an H∞ step with the uncertainty channels unscaled:
        # far worse at first, 41.9 on the Fig. 10 plant, but a lower fixed point, 1.470 after
        # 3 iterations against 1.478). The K-step's γ is on the D-scaled plant; the nominal
        # γ is recomputed below
        if dk_start not in DK_STARTS:
            raise ValueError(f"D-K start {dk_start!r}: expected one of {DK_STARTS}")
        pn = nominal_plant(g)
        h0 = hinf.synthesize(pn, g.nmeas, g.ncon, grid, margin=gamma_margin)
        runs: dict[str, dk.DkResult | str] = {}
        for i, start in enumerate(DK_STARTS[:2] if dk_start == DK_BOTH else (dk_start,)):
            def step(it: int, _mu: float, i: int = i) -> None:
                if on_dk_step is not None:
                    on_dk_step(i * (dk_iterations + 1) + it + 1)
            try:
                runs[start] = dk.iterate(g.p, g.nmeas, g.ncon, g.n_unc, dk_iterations,
                                         gamma_margin, omega=dk_grid,
                                         k0=h0.k if start == DK_FROM_HINF else None,
                                         gamma_lo=h0.gamma_min / 1.02, on_iteration=step)
            except RuntimeError as exc:  # e.g. no verified H∞ controller for D = I
                runs[start] = str(exc)
        done = {k: r for k, r in runs.items() if isinstance(r, dk.DkResult)}
        if not done:
            raise RuntimeError(f"D-K iteration failed from every start: {runs}")
        chosen = min(done, key=lambda k: done[k].mu_rp)
        res = done[chosen]
        kv = res.k
        gamma = gamma_min = float("nan")
        extra = {"dk_history": res.history, "dk_best_iteration": res.iteration,
                 "dk_d_orders": res.d_orders, "dk_mu_rp_upper": res.mu_rp,
                 "dk_start": (f"H-infinity controller of the nominal plant (iteration 0), "
                              f"gamma {h0.gamma:.4g}, smallest found {h0.gamma_min:.4g}"
                              if chosen == DK_FROM_HINF else
                              "D = I (H-infinity on the plant with its uncertainty channels)"),
                 "dk_nominal_gamma_min": h0.gamma_min,
                 "dk_starts": {k: (r.mu_rp if isinstance(r, dk.DkResult) else r)
                               for k, r in runs.items()},
                 "dk_histories": {k: r.history for k, r in done.items()}}
    elif method == METHOD_HINF:
        pn = nominal_plant(g)
        h = hinf.synthesize(pn, g.nmeas, g.ncon, grid, margin=gamma_margin)
        kv, gamma, gamma_min = h.k, h.gamma, h.gamma_min
    else:
        raise ValueError(f"synthesis method {method!r}: expected one of {METHODS}")
    ok, norm_full, _ = hinf.check(pn, kv, nmeas, g.ncon, grid)
    if not ok:
        raise RuntimeError("synthesised controller does not stabilise the generalised plant")
    if method == METHOD_MU:
        gamma = gamma_min = norm_full
    mu_grid = analysis.OMEGA if mu_grid is None else mu_grid
    mu_full, _, _ = analysis.rs_mu(g, kv, mu_grid)

    kr, hsv = reduce(kv, g, reduce_tol, max_order)
    ok_r, norm_red, _ = hinf.check(pn, kr, nmeas, g.ncon, grid)
    mu_red, _, _ = analysis.rs_mu(g, kr, mu_grid)

    kd_v = tustin(kr, ts_s)
    kd = allocate(kd_v, g.alloc)
    stable_d, rho = analysis.discrete_loop(wing, kd)
    stable_d_nogla, rho_nogla = analysis.discrete_loop(wing, kd, gla=False)
    kc = allocate(analysis.inverse_tustin(kd_v), g.alloc)
    margins = analysis.disk_margins(wing, kc)
    alloc = analysis.allocation(wing, kc)
    mu_disc, mu_w_disc, _ = analysis.rs_mu(g, analysis.inverse_tustin(kd_v), mu_grid)
    rp_grid = mu_grid[:: max(1, len(mu_grid) // 80)]
    # D-scaled bound on the unscaled closed loop of the discrete controller's continuous
    # equivalent, on rp_grid plus the loop's resonances, zoomed in on the peaks
    mu_rp, mu_rp_w = analysis.rp_mu_peak(g, analysis.inverse_tustin(kd_v), rp_grid)
    # a perturbation of the structure (σ̄ = 1) achieving ρ(Δ M) there: how much of the upper
    # bound is real
    mu_rp_lo = robust.rp_lower(
        lft_lower(g.p, analysis.inverse_tustin(kd_v), g.nmeas, g.ncon).freqresp(
            np.array([mu_rp_w]))[0], g.n_unc, starts=2)

    summary: dict[str, Any] = {
        "method": ("H-infinity (SLICOT SB10FD, own gamma bisection) on the Fig. 10 plant; "
                   "robust stability by a D-scaled mu upper bound" if method == METHOD_HINF else
                   "mu-synthesis: D-K iteration with dynamic D scales (stable minimum-phase "
                   "fits, order 0-4 chosen per block) around SB10FD, from the H-infinity "
                   "controller"),
        "synthesis_method": method,
        "gamma": gamma,
        "gamma_min_found": gamma_min,
        "gamma_recomputed_full_order": norm_full,
        "gamma_recomputed_reduced": norm_red if ok_r else math.inf,
        "mu_rs_upper_bound_full_order": mu_full,
        "mu_rs_upper_bound_reduced": mu_red,
        "mu_rs_upper_bound_discrete": mu_disc,
        "mu_rs_peak_frequency_rad_s": mu_w_disc,
        "robustly_stable": bool(mu_disc < 1.0),
        "mu_rp_upper_bound": mu_rp,
        "mu_rp_upper": mu_rp,
        "mu_rp_peak_frequency_rad_s": mu_rp_w,
        "mu_rp_lower": mu_rp_lo,
        "robust_performance": bool(mu_rp < 1.0),
        "mu_grid": {"from_rad_s": float(mu_grid[0]), "to_rad_s": float(mu_grid[-1]),
                    "points": len(mu_grid), "rp_points": len(rp_grid)},
        "order_full": kv.n,
        "order_reduced": kr.n,
        "hankel_singular_values": hsv,
        "discrete_loop_stable": stable_d,
        "discrete_loop_spectral_radius": rho,
        "discrete_loop_stable_gla_off": stable_d_nogla,
        "discrete_loop_spectral_radius_gla_off": rho_nogla,
        "disk_margins_flap_inputs": margins,
        **alloc,
        "plant_sha256": wing.digest(),
        "plant_source": _shown_path(wing.source),
        "plant_delay_s": wing.delay_s,
        "allocation_matrix": g.alloc.tolist(),
        "allocation": ("fixed tracking direction 1:1:1/2:1/2 + outer-flap GLA directions"
                       if g.alloc.shape[1] < 4 else "from the per-flap weights (no matrix)"),
        "weights": w.as_dict(),
        "weights_set": (WEIGHTS_FREE if isinstance(w, free_allocation.FreeWeights)
                        else WEIGHTS_FIG10),
        "uncertainty": "Eq. 9: multiplicative input (4 flaps) and output (M_x, acc1..4) "
                       "complex diagonal uncertainty, weights W_i, W_o in weights.py",
        "synthesis_time_s": round(time.perf_counter() - t0, 1),
        **extra,
    }
    design = Design(
        name=name, a=kd.a, b=kd.b, c=kd.c, d=kd.d, ts_s=ts_s, placeholder=False,
        description=("Robust integrated inner loop (roll-moment tracking + GLA on the outer "
                     "flaps), synthesised by sewt design for the stand-in wing"),
        metadata=summary,
    )
    return SynthesisReport(design, summary)
