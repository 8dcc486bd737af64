"""D-K iteration with constant (frequency-independent) D scales around SB10FD.

Structure: Δ = diag(δ_1 … δ_9, Δ_perf) — nine complex scalars of Eq. 9 and one full
block closing the performance channels. K-step: H∞ synthesis on D P D⁻¹. D-step: the
constant positive diagonal D on the uncertainty channels minimising the peak over
frequency of σ̄(D M(jω) D⁻¹) (performance channels scaled by 1). Constant D keeps the
controller order equal to the plant's; the frequency-dependent μ bound is evaluated
afterwards (robust.py) and is what is reported.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize

from sewt.codegen.synthesis import hinf
from sewt.codegen.synthesis.lti import SS, lft_lower


@dataclass
class DkResult:
    k: SS
    d: np.ndarray
    gamma: float
    history: list[dict[str, float]] = field(default_factory=list)


def scale(p: SS, d: np.ndarray, n_unc: int) -> SS:
    nz = p.shape[0]
    nw = p.shape[1]
    left = np.ones(nz)
    right = np.ones(nw)
    left[:n_unc] = d
    right[:n_unc] = 1.0 / d
    return SS(p.a, p.b * right[None, :], p.c * left[:, None], p.d * left[:, None] * right[None, :])


def d_step(cl: SS, n_unc: int, nz: int, nw: int, omega: np.ndarray, d0: np.ndarray) -> tuple[
        np.ndarray, float]:
    g = cl.freqresp(omega)[:, :nz, :nw]

    def peak(logd: np.ndarray) -> float:
        d = np.exp(logd)
        left = np.ones(nz)
        right = np.ones(nw)
        left[:n_unc] = d
        right[:n_unc] = 1.0 / d
        return max(np.linalg.svd(left[:, None] * m * right[None, :], compute_uv=False)[0]
                   for m in g)

    x0 = np.log(d0)
    res = minimize(peak, x0, method="Nelder-Mead",
                   options={"xatol": 1e-3, "fatol": 1e-4, "maxiter": 3000, "adaptive": True})
    x = res.x if res.fun < peak(x0) else x0
    return np.exp(x), float(min(res.fun, peak(x0)))


def iterate(p: SS, nmeas: int, ncon: int, n_unc: int, d0: np.ndarray, iterations: int = 3,
            margin: float = 1.1, omega: np.ndarray | None = None) -> DkResult:
    omega = np.logspace(-1, 3.5, 90) if omega is None else omega
    nz, nw = p.shape[0] - nmeas, p.shape[1] - ncon
    d = np.asarray(d0, dtype=float)
    best: DkResult | None = None
    history: list[dict[str, float]] = []
    for it in range(iterations):
        r = hinf.synthesize(scale(p, d, n_unc), nmeas, ncon, omega, margin=margin)
        cl = lft_lower(p, r.k, nmeas, ncon)
        d_new, peak = d_step(cl, n_unc, nz, nw, omega, d)
        history.append({"iteration": it, "gamma": r.gamma, "gamma_min": r.gamma_min,
                        "scaled_peak_after_d_step": peak})
        if best is None or r.gamma < best.gamma:
            best = DkResult(r.k, d.copy(), r.gamma)
        d = d_new
    assert best is not None
    best.history = history
    return best
