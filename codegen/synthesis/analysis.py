"""Checks of a designed inner loop: closed loops (continuous and discrete with the delay),
robust stability bound, disk margins at the flap inputs, allocation figures."""

from __future__ import annotations

import math

import numpy as np
from scipy.signal import cont2discrete

from sewt.codegen.synthesis import robust
from sewt.codegen.synthesis.generalized_plant import GeneralizedPlant
from sewt.codegen.synthesis.lti import SS, lft_lower
from sewt.host.wing.model import WingModel

OMEGA = np.logspace(-2, 3.6, 240)


def inverse_tustin(kd: SS) -> SS:
    """Exact inverse of the bilinear map: the continuous controller whose Tustin image is kd."""
    ts = kd.dt
    eye = np.eye(kd.n)
    a = 2.0 / ts * (kd.a - eye) @ np.linalg.inv(eye + kd.a)
    # forward map (lti.tustin): Bd = W⁻¹ b T, Cd = c W⁻¹, Dd = d + c W⁻¹ b T/2, W = I − aT/2
    w = eye - a * ts / 2
    b = w @ kd.b / ts
    c = kd.c @ w
    d = kd.d - c @ np.linalg.solve(w, b) * ts / 2
    return SS(a, b, c, d)


def rs_mu(g: GeneralizedPlant, k: SS, omega: np.ndarray = OMEGA) -> tuple[float, float, bool]:
    """(peak μ upper bound, its frequency, nominal closed-loop stable) for controller k
    (inputs [r, y], outputs v: three allocation directions)."""
    cl = lft_lower(g.p, k, g.nmeas, g.ncon)
    if not cl.is_stable():
        return math.inf, 0.0, False
    mu = robust.mu_bound_curve(cl, g.n_unc, omega)
    i = int(np.argmax(mu))
    return float(mu[i]), float(omega[i]), True


def rp_mu(g: GeneralizedPlant, k: SS, omega: np.ndarray = OMEGA) -> tuple[float, float]:
    """(peak robust-performance μ upper bound, its frequency): uncertainty of Eq. 9 and the
    Table 1 objectives together. Above 1 means the weighted objectives are not all met for
    every plant in the uncertainty set (nominal performance is γ)."""
    cl = lft_lower(g.p, k, g.nmeas, g.ncon)
    mu = robust.rp_bound_curve(cl, g.n_unc, omega)
    i = int(np.argmax(mu))
    return float(mu[i]), float(omega[i])


def rp_mu_peak(g: GeneralizedPlant, k: SS, omega: np.ndarray = OMEGA, zooms: int = 3,
               peaks: int = 3) -> tuple[float, float]:
    """(peak robust-performance μ upper bound, its frequency) on a grid that covers the peak:
    `omega`, 4 points a decade beyond it out to 1e-4 and 1e7 rad/s, the damped frequencies
    of the closed loop's lightly damped poles, then
    `zooms` times a 9-point grid between the neighbours of each of the `peaks` highest local
    maxima. At each frequency the bound is σ̄(D M D⁻¹) of the unscaled closed loop for the
    best D found by two searches (dk.d_scales: BFGS with the exact gradient, warm-started;
    robust.rp_upper: Nelder–Mead from D = I, at the maxima): any D gives a valid bound."""
    from sewt.codegen.synthesis import dk  # dk imports hinf; keep analysis importable alone

    cl = lft_lower(g.p, k, g.nmeas, g.ncon)
    n = g.n_unc

    def bound(w: np.ndarray) -> np.ndarray:
        mus, _ = dk.d_step(cl.freqresp(w), n)
        return mus

    # the ends: 4 points a decade out to 1e-4 and 1e7 rad/s (≈ DC and the feedthrough: the
    # free-allocation plant's bound was largest at 1e6 rad/s, beyond the 4000 of the grid)
    ends = np.logspace(-4, 7, 45)
    wide = np.union1d(omega, ends[(ends < omega[0]) | (ends > omega[-1])])
    grid = dk.grid_with_resonances(cl, wide)
    mus = bound(grid)
    for _ in range(zooms):
        inner = np.nonzero((mus[1:-1] >= mus[:-2]) & (mus[1:-1] >= mus[2:]))[0] + 1
        cands = sorted({int(i) for i in inner} | {int(np.argmax(mus))}, key=lambda i: -mus[i])
        new = [np.linspace(grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)], 9)
               for i in cands[:peaks]]
        extra = np.setdiff1d(np.concatenate(new), grid)
        grid = np.concatenate([grid, extra])
        mus = np.concatenate([mus, bound(extra)])
        order = np.argsort(grid)
        grid, mus = grid[order], mus[order]
    top = np.argsort(mus)[::-1][:peaks]
    for i in top:  # a second search where it matters; the smaller bound is the valid one
        mus[i] = min(mus[i], robust.rp_upper(cl.freqresp(grid[i:i + 1])[0], n))
    i = int(np.argmax(mus))
    return float(mus[i]), float(grid[i])


def discrete_loop(wing: WingModel, kd: SS, compute_delay_samples: int = 1,
                  gla: bool = True) -> tuple[bool, float]:
    """The 1 kHz loop: wing ZOH at kd.dt, flap delay in whole samples, one extra sample for
    the DAQ mean / computation; kd has inputs [r, M_x, acc1..4] and 4 flap outputs.
    Returns (stable, spectral radius)."""
    ts = kd.dt
    ad, bd, cd, _, _ = cont2discrete((wing.a, wing.b[:, :4], wing.c[:5], np.zeros((5, 4))), ts,
                                     "zoh")
    nd = round(wing.delay_s / ts) + compute_delay_samples
    n, nk = ad.shape[0], kd.n
    # delay line z: z_1 = u(k-1), ..., z_nd = u(k-nd); the wing sees u(k-nd)
    nz = 4 * nd
    big = np.zeros((n + nz + nk, n + nz + nk))
    bk_y = kd.b[:, 1:].copy()
    dk_y = kd.d[:, 1:].copy()
    if not gla:
        bk_y[:, 1:] = 0.0
        dk_y[:, 1:] = 0.0
    # wing
    big[:n, :n] = ad
    if nd:
        big[:n, n + nz - 4:n + nz] = bd
        # delay line shift: z_1 <- u(k) = Ck xk + Dk y(k)
        big[n:n + 4, :n] = dk_y @ cd
        big[n:n + 4, n + nz:] = kd.c
        for j in range(1, nd):
            big[n + 4 * j:n + 4 * (j + 1), n + 4 * (j - 1):n + 4 * j] = np.eye(4)
    else:
        big[:n, :n] += bd @ dk_y @ cd
        big[:n, n + nz:] = bd @ kd.c
    big[n + nz:, :n] = bk_y @ cd
    big[n + nz:, n + nz:] = kd.a
    rho = float(np.max(np.abs(np.linalg.eigvals(big))))
    return rho < 1.0, rho


def disk_margins(wing: WingModel, k: SS, omega: np.ndarray = OMEGA) -> list[dict[str, float]]:
    """Loop-at-a-time balanced disk margins at the four flap inputs (others closed), with
    the continuous wing including the exact delay e^(−sτ)."""
    g = wing.freqresp(omega)[:, :5, :4]
    kk = k.freqresp(omega)[:, :, 1:]  # feedback part K_y (4 × 5)
    out = []
    for i in range(4):
        peak = 0.0
        for w in range(len(omega)):
            loop = -kk[w] @ g[w]  # L = −K_y G (negative-feedback convention)
            r = [j for j in range(4) if j != i]
            li = loop[i, i] - loop[i, r] @ np.linalg.solve(np.eye(3) + loop[np.ix_(r, r)],
                                                            loop[r, i])
            peak = max(peak, abs((1 - li) / (1 + li)))
        alpha = 2.0 / peak
        gm = (2 + alpha) / (2 - alpha) if alpha < 2 else math.inf
        out.append({"flap": i + 1, "disk_alpha": alpha,
                    "gain_margin_db": 20 * math.log10(gm) if math.isfinite(gm) else math.inf,
                    "phase_margin_deg": math.degrees(2 * math.atan(alpha / 2))})
    return out


def allocation(wing: WingModel, k: SS, omega_track: float = 1.0,
               omega_gla: float = 2 * math.pi * 8.5) -> dict[str, float]:
    """Inner/outer ratio of the tracking response, and inner/outer ratio of the gust response
    at the first mode, both from the continuous closed loop (no uncertainty)."""
    res = {}
    for w, key in ((omega_track, "track"), (omega_gla, "gla")):
        g = wing.freqresp(np.array([w]))[0]
        kr = k.freqresp(np.array([w]))[0]
        gyu, gyd = g[:5, :4], g[:5, 4:5]
        ky, kref = kr[:, 1:], kr[:, :1]
        s = np.linalg.inv(np.eye(4) - ky @ gyu)
        u = s @ (kref if key == "track" else ky @ gyd)
        mag = np.abs(u[:, 0])
        res[f"{key}_inner_over_outer"] = float((mag[0] + mag[1]) / (mag[2] + mag[3]))
    return res
