"""μ-synthesis by D-K iteration with dynamic D scales (paper §5.2).

Structure: Δ = diag(δ_1 … δ_9, Δ_perf) — the nine complex scalars of Eq. 9 and one full
complex block closing the performance channels (robust performance). One iteration:

  K-step  H∞ synthesis (SB10FD at fixed γ, own bisection, closed loop and norm re-checked:
          hinf.py) on the scaled plant D P D⁻¹, D = diag(D_1(s) … D_9(s), I);
  D-step  at each frequency of a grid, the diagonal d_i(ω) > 0 minimising σ̄(d M(jω) d⁻¹)
          for the closed loop M of the *unscaled* plant (the μ upper bound; the bound is valid
          for any d, so the reported μ does not depend on the fit);
  fit     each d_i(ω) by a stable, minimum-phase, biproper D_i(s) of order 0 … 4, the lowest
          order within 0.25 (ln) RMS of the best (fit.py), so D_i⁻¹ is stable too.

The controller with the lowest peak μ upper bound over all iterations is returned (D-K is not
monotonic once fits are involved). The performance block's scale is fixed at 1 (only ratios
matter).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize

from sewt.codegen.synthesis import hinf
from sewt.codegen.synthesis.fit import fit_auto, invert
from sewt.codegen.synthesis.lti import SS, append, lft_lower, series

MAX_D_ORDER = 4


@dataclass
class DkResult:
    k: SS
    mu_rp: float
    mu_rp_frequency_rad_s: float
    iteration: int
    d_orders: list[int]
    history: list[dict[str, float | int | str | list[int]]] = field(default_factory=list)


def identity(n: int) -> SS:
    return SS(np.zeros((0, 0)), np.zeros((0, n)), np.zeros((n, 0)), np.eye(n))


def scaled_plant(p: SS, scales: list[SS], nmeas: int, ncon: int) -> SS:
    """diag(D, I) P diag(D⁻¹, I) on the first len(scales) inputs and outputs of P."""
    nu = len(scales)
    nz, nw = p.shape[0] - nmeas, p.shape[1] - ncon
    left = append(*scales, identity(nz - nu + nmeas))
    right = append(*[invert(d) for d in scales], identity(nw - nu + ncon))
    return series(series(right, p), left)


def d_scales(m: np.ndarray, n_unc: int, x0: np.ndarray) -> tuple[float, np.ndarray]:
    """(μ upper bound, log d) at one frequency for Δ = diag(δ_1..δ_n_unc, Δ_perf)."""
    nz, nw = m.shape

    def sigma(logd: np.ndarray) -> float:
        left = np.ones(nz)
        right = np.ones(nw)
        left[:n_unc] = np.exp(logd)
        right[:n_unc] = np.exp(-logd)
        return float(np.linalg.svd(left[:, None] * m * right[None, :], compute_uv=False)[0])

    res = minimize(sigma, x0, method="Nelder-Mead",
                   options={"xatol": 1e-3, "fatol": 1e-5, "maxiter": 3000, "adaptive": True})
    if res.fun < sigma(x0):
        return float(res.fun), res.x
    return sigma(x0), x0


def iterate(p: SS, nmeas: int, ncon: int, n_unc: int, iterations: int = 3,
            margin: float = 1.1, omega: np.ndarray | None = None,
            k0: SS | None = None, log: list[str] | None = None) -> DkResult:
    """D-K iteration from D = I (or from the D scales of a given first controller k0)."""
    omega = np.logspace(-1, 3.4, 60) if omega is None else omega
    scales = [identity(1) for _ in range(n_unc)]
    best: DkResult | None = None
    history: list[dict[str, float | int | str | list[int]]] = []
    k = k0
    for it in range(iterations + (1 if k0 is not None else 0)):
        t0 = time.perf_counter()
        gamma = float("nan")
        if k is None or it > 0:
            try:
                r = hinf.synthesize(scaled_plant(p, scales, nmeas, ncon), nmeas, ncon, omega,
                                    margin=margin, rel_tol=0.02)
            except RuntimeError as exc:  # no verified controller on this scaled plant
                history.append({"iteration": it, "stopped": str(exc)})
                if best is None:
                    raise
                break
            # the K-step's controller works on the unscaled plant: D acts on Δ's channels only
            k, gamma = r.k, r.gamma
        cl = lft_lower(p, k, nmeas, ncon)
        if not cl.is_stable():
            raise RuntimeError(f"D-K iteration {it}: controller does not stabilise the plant")
        g = cl.freqresp(omega)
        mus = np.zeros(len(omega))
        logd = np.zeros((len(omega), n_unc))
        x = np.zeros(n_unc)
        for i, m in enumerate(g):  # warm start from the neighbouring frequency
            mus[i], x = d_scales(m, n_unc, x)
            logd[i] = x
        peak = int(np.argmax(mus))
        fits = [fit_auto(omega, np.exp(logd[:, j]), MAX_D_ORDER)
                for j in range(n_unc)]
        scales = [f.ss for f in fits]
        orders = [f.order for f in fits]
        entry: dict[str, float | int | str | list[int]] = {
            "iteration": it, "gamma_scaled": gamma, "mu_rp_upper": float(mus[peak]),
            "mu_rp_frequency_rad_s": float(omega[peak]), "controller_order": k.n,
            "d_orders": orders, "seconds": round(time.perf_counter() - t0, 1)}
        history.append(entry)
        if log is not None:
            log.append(str(entry))
        if best is None or mus[peak] < best.mu_rp:
            best = DkResult(k, float(mus[peak]), float(omega[peak]), it, orders)
    assert best is not None
    best.history = history
    return best
