"""μ-synthesis by D-K iteration with dynamic D scales (paper §5.2).

Structure: Δ = diag(δ_1 … δ_9, Δ_perf) — the nine complex scalars of Eq. 9 and one full
complex block closing the performance channels (robust performance). One iteration:

  D-step  at each frequency of a grid, the diagonal d_i(ω) > 0 minimising σ̄(d M(jω) d⁻¹)
          for the closed loop M of the *unscaled* plant with the current controller (BFGS on
          log d with the exact gradient σ̄ (|u_i|² − |v_i|²), warm-started from the
          neighbouring frequency). That minimum is the μ upper bound of this controller: valid
          for any d, so it does not depend on the fit;
  fit     each d_i(ω) by a stable, minimum-phase, biproper D_i(s) of order 0 … 4 (fit.py; the
          order of lowest weighted log error, corners within a decade of the grid, dampings
          ≥ ZETA_MIN), so D_i⁻¹ is stable too; re-fitted (fit_scales) until σ̄(D(jω) M D(jω)⁻¹)
          of the *fitted* D keeps the peak within FIT_TOL: only then is the current controller
          a point of the next K-step at γ ≈ μ_peak (the γ the K-step has to beat);
  K-step  H∞ (SB10FD at fixed γ, own bisection between the nominal optimum and the current
          controller's scaled norm, every controller checked by the closed-loop poles and a
          recomputed AB13DD norm: hinf.py) on D P D⁻¹, D = diag(D_1(s) … D_9(s), I), minimal
          and balanced; the stabilising controller of lowest scaled norm is kept.

The grid is OMEGA plus the damped frequencies of the loop's lightly damped poles (a resonance
between grid points is invisible to the D-step and gets fitted between the points), extended
by a decade at a time (to OMEGA_LIMITS) while the bound peaks at one of its ends.

Iteration 0 is either an H∞ step on the unscaled plant or a given controller k0 (`sewt design
--method mu` starts from the H∞ design's controller, so D-K can only improve on it). The
iteration stops when a K-step does not lower the peak (D-K is not monotonic once fits are
involved) or lowers it by less than MIN_GAIN; the controller with the lowest peak is
returned. The performance block's scale is fixed at 1 (only ratios matter).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import control as ct
import numpy as np
from scipy.linalg import matrix_balance
from scipy.optimize import minimize
from slycot.exceptions import SlycotError

from sewt.codegen.synthesis import hinf
from sewt.codegen.synthesis.fit import Fit, fit_auto, fit_magnitude, invert
from sewt.codegen.synthesis.lti import SS, append, lft_lower, series

MAX_D_ORDER = 4
OMEGA = np.logspace(-2, 3.6, 100)  # D-step grid (rad/s): the μ check's range
OMEGA_LIMITS = (1e-4, 1e6)  # the grid is extended by decades up to these when μ peaks at an end
FIT_TOL = 0.01          # fitted-D peak within 1 % of the μ peak
FIT_ROUNDS = 15
FIT_WEIGHT_STEP = 10.0
FIT_ORDER_GAIN = 0.0    # the order of the lowest weighted RMS: a coarser choice (within 0.1 ln
# of the best) left the scaled peak ×4 above μ on the wing's plant
MIN_GAIN = 0.002        # a K-step must lower the peak by 0.2 % to go on
HSV_TOL = 1e-9
BALANCE_TOL = 1e-4
GAMMA_TRIES = (1.003, 1.01, 1.03)  # K-step: controllers also tried at these × γ_min
ZETA_MIN = 0.2          # no D-scale resonance narrower than ≈ the grid's spacing (×1.14)


@dataclass
class DkResult:
    k: SS
    mu_rp: float
    mu_rp_frequency_rad_s: float
    iteration: int
    d_orders: list[int]  # orders of the D scales of the K-step that made k ([] for iteration 0)
    history: list[dict[str, float | int | str | list[int]]] = field(default_factory=list)


def identity(n: int) -> SS:
    return SS(np.zeros((0, 0)), np.zeros((0, n)), np.zeros((n, 0)), np.eye(n))


def balance(sys: SS) -> SS:
    """Diagonal state similarity (LAPACK gebal on A, no permutation): the same system with
    rows and columns of A of comparable size (D scales with corners decades apart)."""
    if not sys.n:
        return sys
    _, t = matrix_balance(sys.a, permute=False, separate=True)
    s = t[0]
    return SS(sys.a * (1 / s)[:, None] * s[None, :], sys.b / s[:, None], sys.c * s[None, :],
              sys.d, sys.dt)


def minimal_balanced(sys: SS, tol: float = HSV_TOL) -> SS:
    """A stable system in balanced coordinates without its states of Hankel singular value
    below tol × the largest (control.balred, truncation error ≤ 2 Σ discarded ≈ 1e-8 of the
    norm). D P D⁻¹ is nearly non-minimal (the scales' poles and zeros meet P's feedthrough
    channels) and SB10FD's central controller on the raw series connection missed its own γ
    (‖F_l‖ 2.61 at γ = 1.59 on the wing); on the balanced minimal one it meets it. An
    unstable system, or one whose truncation moved the response by more than BALANCE_TOL, is
    only state-balanced (`balance`)."""
    if not sys.n or not sys.is_stable():
        return balance(sys)
    cs = ct.ss(sys.a, sys.b, sys.c, sys.d)
    try:
        with np.errstate(invalid="ignore"):  # hsvd takes √ of eigenvalues that round below 0
            hsv = np.real(np.asarray(ct.hsvd(cs)))
        hsv = np.where(np.isfinite(hsv), np.abs(hsv), 0.0)
        n = max(1, int(np.sum(hsv > tol * np.max(hsv))))
        red = ct.balred(cs, n, method="truncate")
    except (SlycotError, ValueError, np.linalg.LinAlgError):
        # the Lyapunov solver gave up (SB03MD INFO 129 on a D-K run from D = I on the wing)
        return balance(sys)
    out = SS(np.asarray(red.A), np.asarray(red.B), np.asarray(red.C), np.asarray(red.D))
    w = np.logspace(-3, 4, 15)
    ref = sys.freqresp(w)
    # balancing with ill-conditioned gramians moves the response by ≈ 4e-6 (relative) on the
    # wing; the K-step only needs the scaled plant to that accuracy (μ is recomputed on the
    # unscaled plant), and SB10FD does far better on this realisation than on the raw one
    if np.max(np.abs(out.freqresp(w) - ref)) > BALANCE_TOL * np.max(np.abs(ref)):
        return balance(sys)  # truncation went wrong: keep all states
    return out


def scaled_plant(p: SS, scales: list[SS], nmeas: int, ncon: int) -> SS:
    """diag(D, I) P diag(D⁻¹, I) on the first len(scales) inputs and outputs of P, minimal
    and balanced."""
    nu = len(scales)
    nz, nw = p.shape[0] - nmeas, p.shape[1] - ncon
    left = append(*scales, identity(nz - nu + nmeas))
    right = append(*[invert(d) for d in scales], identity(nw - nu + ncon))
    return minimal_balanced(series(series(right, p), left))


def _sigma_grad(logd: np.ndarray, m: np.ndarray, n_unc: int) -> tuple[float, np.ndarray]:
    logd = np.clip(logd, -30.0, 30.0)
    left = np.ones(m.shape[0])
    right = np.ones(m.shape[1])
    left[:n_unc] = np.exp(logd)
    right[:n_unc] = np.exp(-logd)
    u, s, vh = np.linalg.svd(left[:, None] * m * right[None, :])
    # dσ̄/d log d_i = σ̄ (|u_i|² − |v_i|²) for the leading singular pair
    return float(s[0]), float(s[0]) * (np.abs(u[:n_unc, 0]) ** 2 - np.abs(vh[0, :n_unc]) ** 2)


def d_scales(m: np.ndarray, n_unc: int, x0: np.ndarray) -> tuple[float, np.ndarray]:
    """(μ upper bound, log d) at one frequency for Δ = diag(δ_1..δ_n_unc, Δ_perf):
    min over d of σ̄(diag(d, I) M diag(d⁻¹, I)), from x0 and from d = 1."""
    best_s, best_x = _sigma_grad(x0, m, n_unc)[0], np.clip(x0, -30.0, 30.0)
    for start in (x0, np.zeros(n_unc)):
        res = minimize(_sigma_grad, start, args=(m, n_unc), jac=True, method="BFGS",
                       options={"gtol": 1e-7, "maxiter": 400})
        x = np.clip(res.x, -30.0, 30.0)
        s = _sigma_grad(x, m, n_unc)[0]
        if s < best_s:
            best_s, best_x = s, x
    return best_s, best_x


def d_step(g: np.ndarray, n_unc: int) -> tuple[np.ndarray, np.ndarray]:
    """(μ upper bound per frequency, log d per frequency) of a frequency response g."""
    mus = np.zeros(len(g))
    logd = np.zeros((len(g), n_unc))
    x = np.zeros(n_unc)
    for i, m in enumerate(g):  # warm start from the neighbouring frequency
        mus[i], x = d_scales(m, n_unc, x)
        logd[i] = x
    return mus, logd


def scaled_sigma(g: np.ndarray, dvals: np.ndarray, n_unc: int) -> np.ndarray:
    """σ̄(diag(D(jω), I) M(jω) diag(D(jω)⁻¹, I)) per frequency; dvals (n_omega, n_unc)
    complex (the fitted scales' frequency responses)."""
    nw, nz = g.shape[0], g.shape[1]
    left = np.ones((nw, nz), dtype=complex)
    right = np.ones((nw, g.shape[2]), dtype=complex)
    left[:, :n_unc] = dvals
    right[:, :n_unc] = 1 / dvals
    return np.linalg.svd(left[:, :, None] * g * right[:, None, :], compute_uv=False)[:, 0]


def _towards(m: np.ndarray, n_unc: int, x_from: np.ndarray, x_to: np.ndarray,
             theta: float) -> np.ndarray:
    """The point nearest x_from on the segment x_from → x_to with σ̄ ≤ theta (x_to, the
    optimum, satisfies it when μ ≤ theta). σ̄(e^x M e^−x) is convex in x, so the set is
    convex and bisection finds its boundary."""
    if _sigma_grad(x_from, m, n_unc)[0] <= theta:
        return x_from
    lo, hi = 0.0, 1.0
    for _ in range(25):
        mid = 0.5 * (lo + hi)
        if _sigma_grad(x_from + mid * (x_to - x_from), m, n_unc)[0] <= theta:
            hi = mid
        else:
            lo = mid
    return x_from + hi * (x_to - x_from)


def fit_scales(omega: np.ndarray, g: np.ndarray, mus: np.ndarray, logd: np.ndarray,
               n_unc: int, max_order: int = MAX_D_ORDER,
               ) -> tuple[list[Fit], np.ndarray, int]:
    """D_i(s) fitted to d_i(ω) until the fitted scaling keeps the peak: σ̄(D(jω) M D(jω)⁻¹)
    ≤ (1 + FIT_TOL) μ_peak on the grid, so the current controller is a point of the next
    K-step at γ ≈ μ_peak. Round 1 fits d(ω) (orders by fit_auto, log error weighted by
    1 + (μ/μ_peak)⁶: twice as much at the peak). Each further round moves the data, at every
    frequency where the fitted scaling exceeds μ_peak, from the fit towards the optimum d(ω)
    just far enough to bring σ̄ down to μ_peak (`_towards`), multiplies the weight there by
    FIT_WEIGHT_STEP, and refits from the previous parameters. Returns (fits, σ̄ with the
    fitted D, rounds)."""
    peak = float(np.max(mus))
    weight = 1.0 + (mus / peak) ** 6
    corners = (omega[0] / 10, omega[-1] * 10)
    data = logd.copy()
    best: tuple[list[Fit], np.ndarray] | None = None
    fits: list[Fit] = []
    rounds = 0
    while rounds < FIT_ROUNDS:
        rounds += 1
        if not fits:
            fits = [fit_auto(omega, np.exp(data[:, j]), max_order, rel_gain=FIT_ORDER_GAIN,
                             weight=weight, corner_range=corners, zeta_min=ZETA_MIN)
                    for j in range(n_unc)]
        else:
            fits = [fit_magnitude(omega, np.exp(data[:, j]), f.order, weight=weight,
                                  corner_range=corners, zeta_min=ZETA_MIN, x_start=f.x,
                                  random_starts=0) for j, f in enumerate(fits)]
        dvals = np.array([f.ss.freqresp(omega)[:, 0, 0] for f in fits]).T
        sc = scaled_sigma(g, dvals, n_unc)
        if best is None or sc.max() < best[1].max():
            best = (fits, sc)
        if sc.max() <= (1 + FIT_TOL) * peak:
            break
        xf = np.log(np.abs(dvals))
        data = xf.copy()
        for i in np.nonzero(sc > peak)[0]:
            data[i] = _towards(g[i], n_unc, xf[i], logd[i], peak)
            weight[i] *= FIT_WEIGHT_STEP
    assert best is not None
    return best[0], best[1], rounds


def grid_with_resonances(cl: SS, omega: np.ndarray, zeta: float = 0.3) -> np.ndarray:
    """omega plus the damped frequencies of the closed loop's lightly damped poles inside its
    range: a resonance narrower than the grid's spacing would be missed by the D-step (and
    the bound), and fitted between the points."""
    p = cl.poles()
    wn = np.abs(p)
    light = (p.imag > 0) & (-p.real < zeta * np.maximum(wn, 1e-300))
    w = p.imag[light]
    return np.unique(np.concatenate([omega, w[(w > omega[0]) & (w < omega[-1])]]))


def k_step(ps: SS, nmeas: int, ncon: int, k: SS, omega: np.ndarray, gamma_lo: float,
           margin: float, rel_tol: float = 0.01) -> tuple[SS, float, float]:
    """H∞ on the scaled plant: bisection on γ between gamma_lo (the nominal optimum, a lower
    bound) and the current controller's scaled norm; a γ counts only if SB10FD's controller
    gives a stable loop with a recomputed AB13DD norm ≤ γ (on D-scaled plants SB10FD returned
    controllers well above their γ). Returns (of every stabilising controller SB10FD gave in
    the search and at GAMMA_TRIES and margin × γ_min, the one of lowest recomputed scaled
    norm; that norm; γ_min). The lowest norm, not margin × γ_min: μ ≤ the scaled norm, and
    D-K's steps are small (1.5124 → 1.5102 on the wing), so a 2 % margin already lost one."""
    ok, current, _ = hinf.check(ps, k, nmeas, ncon, omega)
    hi = current * 1.02 if ok else float("inf")
    verified: dict[float, tuple[SS, float]] = {}  # every stabilising controller, its norm

    def feasible(gam: float) -> bool:
        kk = hinf.controller_at(ps, nmeas, ncon, gam)
        if kk is None:
            return False
        good, norm, _ = hinf.check(ps, kk, nmeas, ncon, omega)
        if good:  # a candidate even when it misses γ (1.4841 at γ = 1.4825 on the wing)
            verified[gam] = (kk, norm)
        return good and norm <= gam * 1.0001

    if not np.isfinite(hi) or not feasible(hi):
        hi = max(gamma_lo, 1.0) * 2
        for _ in range(30):
            if feasible(hi):
                break
            hi *= 2
        else:
            raise RuntimeError("D-K K-step: no verified controller on the scaled plant")
    gamma_min = hinf.bisect_gamma(feasible, gamma_lo, hi, rel_tol)
    for factor in (*GAMMA_TRIES, margin):  # SB10FD's norm near γ_min varies from γ to γ
        feasible(factor * gamma_min)
    kk, norm = min(verified.values(), key=lambda v: v[1])
    return kk, norm, gamma_min


def iterate(p: SS, nmeas: int, ncon: int, n_unc: int, iterations: int = 3,
            margin: float = 1.1, omega: np.ndarray | None = None,
            k0: SS | None = None, log: list[str] | None = None,
            gamma_lo: float = 0.0,
            on_iteration: Callable[[int, float], None] | None = None) -> DkResult:
    """D-K iteration from D = I (an H∞ step on the unscaled plant with its uncertainty
    channels) or from a given controller k0; `iterations` K-steps on D-scaled plants after
    iteration 0. gamma_lo: a γ known to be infeasible (or optimal) for the scaled problems,
    e.g. the nominal plant's optimal γ (‖D M D⁻¹‖∞ ≥ ‖M_perf‖∞ ≥ that). on_iteration(it,
    μ_RP) after each iteration's D-step (progress: an iteration takes tens of seconds)."""
    omega = OMEGA if omega is None else omega
    best: DkResult | None = None
    history: list[dict[str, float | int | str | list[int]]] = []
    k = k0
    fits: list[Fit] = []
    used: list[int] = []  # orders of the D scales the current k was synthesised with
    fitted_peak = float("nan")
    for it in range(iterations + 1):
        t0 = time.perf_counter()
        gamma = float("nan")
        if k is None:  # iteration 0 without k0: H∞ on the unscaled plant
            r = hinf.synthesize(p, nmeas, ncon, omega, margin=margin, rel_tol=0.02)
            k, gamma = r.k, r.gamma
        elif it > 0:
            ps = scaled_plant(p, [f.ss for f in fits], nmeas, ncon)
            used = [f.order for f in fits]
            try:
                k, gamma, _ = k_step(ps, nmeas, ncon, k, omega, gamma_lo, margin)
            except RuntimeError as exc:  # no verified controller on this scaled plant
                history.append({"iteration": it, "stopped": str(exc)})
                break
        cl = lft_lower(p, k, nmeas, ncon)
        if not cl.is_stable():
            raise RuntimeError(f"D-K iteration {it}: controller does not stabilise the plant")
        while True:  # a peak at an end of the grid: extend the grid by a decade there
            grid = grid_with_resonances(cl, omega)
            g = cl.freqresp(grid)
            mus, logd = d_step(g, n_unc)
            peak = int(np.argmax(mus))
            if peak == 0 and omega[0] > OMEGA_LIMITS[0] * 1.0001:
                omega = np.concatenate([omega[0] * np.logspace(-1, 0, 6)[:-1], omega])
            elif peak == len(grid) - 1 and omega[-1] < OMEGA_LIMITS[1] / 1.0001:
                omega = np.concatenate([omega, omega[-1] * np.logspace(0, 1, 6)[1:]])
            else:
                break
        entry: dict[str, float | int | str | list[int]] = {
            "iteration": it, "gamma_scaled": gamma, "mu_rp_upper": float(mus[peak]),
            "mu_rp_frequency_rad_s": float(grid[peak]), "controller_order": k.n,
            "grid_points": len(grid)}
        if it > 0:
            entry["fitted_peak_before"] = fitted_peak  # the K-step's starting point
        improved = best is None or mus[peak] < best.mu_rp * (1 - MIN_GAIN)
        if improved and it < iterations:
            fits, sc, rounds = fit_scales(grid, g, mus, logd, n_unc)
            fitted_peak = float(sc.max())
            entry |= {"d_orders": [f.order for f in fits], "fit_rounds": rounds,
                      "fitted_peak": fitted_peak}
        entry["seconds"] = round(time.perf_counter() - t0, 1)
        history.append(entry)
        if log is not None:
            log.append(str(entry))
        if on_iteration is not None:
            on_iteration(it, float(mus[peak]))
        if best is None or mus[peak] < best.mu_rp:
            best = DkResult(k, float(mus[peak]), float(grid[peak]), it, used)
        if not improved:
            history[-1]["stopped"] = f"K-step lowered the peak by less than {MIN_GAIN:.1%}"
            break
    assert best is not None
    best.history = history
    return best
