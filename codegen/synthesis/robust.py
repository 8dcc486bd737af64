"""Robust stability for the Eq. 9 uncertainty: μ upper bound by diagonal D-scaling.

For the complex diagonal Δ = diag(δ_i,1..4, δ_o,1..5), ‖Δ‖∞ < 1, the loop is robustly
stable iff μ_Δ(M(jω)) < 1 at every ω (M: closed-loop map w_Δ → z_Δ). μ is bounded above
by min_D σ̄(D M D⁻¹), D > 0 diagonal; the minimisation (convex in log D) is done per
frequency by Osborne balancing followed by a local search. The bound is the reported "μ".
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

from sewt.codegen.synthesis.lti import SS

# the D searches wander off to e^±700 scales where a channel barely couples (the optimum is
# at infinity) and the SVD of the overflowed matrix fails: `sewt design --method structured
# --wing` with the wing at 20 m/s stopped on it. Any D gives a valid bound, so clipping log D
# is safe
LOGD_MAX = 50.0


def _sigma(m: np.ndarray, logd: np.ndarray) -> float:
    d = np.exp(np.clip(logd, -LOGD_MAX, LOGD_MAX))
    scaled = d[:, None] * m / d[None, :]
    if not np.all(np.isfinite(scaled)):
        return float("inf")
    return float(np.linalg.svd(scaled, compute_uv=False)[0])


def mu_upper(m: np.ndarray) -> tuple[float, np.ndarray]:
    """Upper bound of μ for a complex-diagonal structure; returns (bound, log D)."""
    x0 = np.clip(_osborne_simple(m), -LOGD_MAX, LOGD_MAX)
    best = minimize(lambda x: _sigma(m, x), x0, method="Nelder-Mead",
                    options={"xatol": 1e-4, "fatol": 1e-6, "maxiter": 4000})
    if best.fun < _sigma(m, x0):
        return float(best.fun), np.clip(best.x, -LOGD_MAX, LOGD_MAX)
    return _sigma(m, x0), x0


def mu_upper_peak(mats: list[np.ndarray]) -> tuple[float, int]:
    """(max over the matrices of `mu_upper`, its index), refining with the local search only
    where Osborne's bound (an upper bound of the refined one) could still exceed the
    largest refined value so far: the same maximum as refining every matrix, faster."""
    osb = sorted(((_sigma(m, _osborne_simple(m)), i) for i, m in enumerate(mats)),
                 reverse=True)
    best, at = 0.0, 0
    for bound, i in osb:
        if bound <= best:
            break
        mu = mu_upper(mats[i])[0]
        if mu > best:
            best, at = mu, i
    return best, at


def _osborne_simple(m: np.ndarray, iters: int = 60) -> np.ndarray:
    """Osborne's iteration on |M|: balances row and column i of D M D⁻¹ (Frobenius optimum)."""
    a = np.abs(m) ** 2
    np.fill_diagonal(a, 0.0)
    logd = np.zeros(a.shape[0])
    for _ in range(iters):
        for i in range(a.shape[0]):
            d2 = np.exp(2 * logd)
            col = float(a[:, i] @ d2)        # Σ_j d_j² |m_ji|²
            row = float(a[i, :] @ (1 / d2))  # Σ_j |m_ij|² / d_j²
            if row > 0 and col > 0:
                logd[i] = 0.25 * np.log(col / row)
    return logd - logd.mean()


def mu_bound_curve(cl: SS, n_unc: int, omega: np.ndarray) -> np.ndarray:
    """μ upper bound of the w_Δ → z_Δ block of `cl` at each frequency."""
    g = cl.freqresp(omega)[:, :n_unc, :n_unc]
    return np.array([mu_upper(m)[0] for m in g])


def rp_upper(m: np.ndarray, n_unc: int) -> float:
    """Robust-performance μ upper bound: Δ = diag(δ_1 … δ_n_unc, Δ_perf) with Δ_perf one full
    complex block closing all performance channels; D = diag(d_1 … d_n, I)."""
    nz, nw = m.shape

    def sigma(logd: np.ndarray) -> float:
        logd = np.clip(logd, -LOGD_MAX, LOGD_MAX)  # as in _sigma
        left = np.ones(nz)
        right = np.ones(nw)
        left[:n_unc] = np.exp(logd)
        right[:n_unc] = np.exp(-logd)
        scaled = left[:, None] * m * right[None, :]
        if not np.all(np.isfinite(scaled)):
            return float("inf")
        return float(np.linalg.svd(scaled, compute_uv=False)[0])

    x0 = np.zeros(n_unc)
    res = minimize(sigma, x0, method="Nelder-Mead",
                   options={"xatol": 1e-4, "fatol": 1e-6, "maxiter": 4000, "adaptive": True})
    return float(min(res.fun, sigma(x0)))


def rp_bound_curve(cl: SS, n_unc: int, omega: np.ndarray) -> np.ndarray:
    """Robust-performance μ upper bound of the whole closed loop at each frequency."""
    return np.array([rp_upper(m, n_unc) for m in cl.freqresp(omega)])


def rp_lower(m: np.ndarray, n_unc: int, starts: int = 4, seed: int = 0) -> float:
    """Robust-performance μ *lower* bound: max ρ(Δ M) over Δ = diag(e^{jθ_1} … e^{jθ_n_unc},
    v uᴴ) with unit complex vectors u, v (σ̄(Δ) = 1, so any Δ found gives a valid bound:
    1/ρ is the size of a destabilising perturbation of the structure). Searched by BFGS over
    θ, u, v from the alignment of the leading singular vectors of the D-scaled M at the
    upper bound's optimum (where the two bounds meet when the upper one is exact) and from
    `starts` random points."""
    nz, nw = m.shape
    pz, pw = nz - n_unc, nw - n_unc

    def delta(x: np.ndarray) -> np.ndarray:
        u = x[n_unc:n_unc + pz] + 1j * x[n_unc + pz:n_unc + 2 * pz]
        v = x[n_unc + 2 * pz:n_unc + 2 * pz + pw] + 1j * x[n_unc + 2 * pz + pw:]
        out = np.zeros((nw, nz), dtype=complex)
        out[:n_unc, :n_unc] = np.diag(np.exp(1j * x[:n_unc]))
        out[n_unc:, n_unc:] = np.outer(v / max(np.linalg.norm(v), 1e-300),
                                       (u / max(np.linalg.norm(u), 1e-300)).conj())
        return out

    def rho(x: np.ndarray) -> float:
        return float(np.max(np.abs(np.linalg.eigvals(delta(x) @ m))))

    # upper-bound optimum: D M D⁻¹ y = σ̄ z; Δ mapping z back to y (blockwise, unit gain)
    logd = np.zeros(n_unc)
    from scipy.optimize import minimize as _min

    def sig(x: np.ndarray) -> float:
        left = np.ones(nz)
        right = np.ones(nw)
        left[:n_unc] = np.exp(np.clip(x, -50, 50))
        right[:n_unc] = np.exp(-np.clip(x, -50, 50))
        return float(np.linalg.svd(left[:, None] * m * right[None, :], compute_uv=False)[0])

    logd = _min(sig, logd, method="Nelder-Mead", options={"maxiter": 2000}).x
    left = np.ones(nz)
    right = np.ones(nw)
    left[:n_unc] = np.exp(logd)
    right[:n_unc] = np.exp(-logd)
    uu, _, vh = np.linalg.svd(left[:, None] * m * right[None, :])
    z, y = uu[:, 0], vh[0].conj()
    x0 = np.concatenate([np.angle(y[:n_unc]) - np.angle(z[:n_unc]),
                         z[n_unc:].real, z[n_unc:].imag, y[n_unc:].real, y[n_unc:].imag])
    rng = np.random.default_rng(seed)
    cands = [x0] + [np.concatenate([rng.uniform(0, 2 * np.pi, n_unc),
                                    rng.normal(size=2 * (pz + pw))]) for _ in range(starts)]
    best = 0.0
    for x in cands:
        res = _min(lambda q: -rho(q), x, method="BFGS", options={"maxiter": 200})
        best = max(best, rho(x), rho(res.x))
    return best
