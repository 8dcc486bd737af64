"""Stable, minimum-phase transfer functions fitted to a magnitude curve.

Used for the D scales of the D-K iteration (a D scale is a magnitude per frequency; any
phase is allowed, so the fit may be minimum phase) and for weights shaped like a wing's
own frequency response. The fit is a product of first- and second-order sections

    H(s) = k · Π (s + z_i)/(s + p_i) · Π (s² + 2ζ_zj ω_zj s + ω_zj²)/(s² + 2ζ_pj ω_pj s + ω_pj²)

parametrised by logarithms of every corner and damping, so each candidate is stable and
minimum phase by construction; biproper, so it is invertible (D⁻¹ is the same fit inverted).
The log magnitude error is minimised by scipy's least squares from several starts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from sewt.codegen.synthesis.lti import SS, series, tf_ss


@dataclass
class Fit:
    ss: SS
    order: int
    rms_log_error: float  # RMS of ln|H| − ln(target) over the fitted frequencies


def _sections(x: np.ndarray, order: int) -> tuple[float, list[tuple[list[float], list[float]]]]:
    k = math.exp(x[0])
    secs: list[tuple[list[float], list[float]]] = []
    i = 1
    for _ in range(order // 2):
        wz, zz, wp, zp = np.exp(x[i:i + 4])
        secs.append(([1.0, 2 * zz * wz, wz * wz], [1.0, 2 * zp * wp, wp * wp]))
        i += 4
    if order % 2:
        z, p = np.exp(x[i:i + 2])
        secs.append(([1.0, z], [1.0, p]))
    return k, secs


def _log_mag(x: np.ndarray, order: int, omega: np.ndarray) -> np.ndarray:
    k, secs = _sections(x, order)
    s = 1j * omega
    out = np.full(len(omega), math.log(k))
    for num, den in secs:
        out += np.log(np.abs(np.polyval(num, s))) - np.log(np.abs(np.polyval(den, s)))
    return out


def to_ss(x: np.ndarray, order: int) -> SS:
    k, secs = _sections(x, order)
    sys = SS(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[k]]))
    for num, den in secs:
        sys = series(sys, tf_ss(num, den))
    return sys


def fit_magnitude(omega: np.ndarray, mag: np.ndarray, order: int,
                  weight: np.ndarray | None = None, zeta_max: float = 5.0) -> Fit:
    """Fit |H(jω)| ≈ mag (> 0) with a stable minimum-phase biproper H of `order`."""
    logm = np.log(np.maximum(mag, 1e-300))
    wts = np.ones_like(omega) if weight is None else weight
    k0 = float(np.exp(np.mean(logm)))
    if order == 0:
        k = float(np.exp(np.sum(wts * logm) / np.sum(wts)))
        err = float(np.sqrt(np.mean((logm - math.log(k)) ** 2)))
        return Fit(SS(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[k]])),
                   0, err)
    lo, hi = math.log(omega[0]), math.log(omega[-1])
    n_par = 1 + 4 * (order // 2) + 2 * (order % 2)
    bounds_lo = np.full(n_par, -np.inf)
    bounds_hi = np.full(n_par, np.inf)
    for j in range(order // 2):  # dampings in [1e-3, zeta_max]
        for off in (2, 4):
            bounds_lo[j * 4 + off] = math.log(1e-3)
            bounds_hi[j * 4 + off] = math.log(zeta_max)
    best: Fit | None = None
    best_x: np.ndarray | None = None
    rng = np.random.default_rng(1)
    starts = [np.linspace(lo, hi, 2 * order + 2)[1:-1]] + [
        np.sort(rng.uniform(lo, hi, 2 * order)) for _ in range(5)]
    for corners in starts:
        x0 = np.zeros(n_par)
        x0[0] = math.log(k0)
        i, c = 1, 0
        for _ in range(order // 2):
            x0[i:i + 4] = [corners[c], math.log(0.5), corners[c + 1], math.log(0.5)]
            i, c = i + 4, c + 2
        if order % 2:
            x0[i:i + 2] = [corners[c], corners[c + 1]]
        x0 = np.clip(x0, bounds_lo + 1e-9, bounds_hi - 1e-9)

        def resid(x: np.ndarray) -> np.ndarray:
            return np.sqrt(wts) * (_log_mag(x, order, omega) - logm)

        res = least_squares(resid, x0, bounds=(bounds_lo, bounds_hi), max_nfev=400 * n_par)
        err = float(np.sqrt(np.mean((_log_mag(res.x, order, omega) - logm) ** 2)))
        if best is None or err < best.rms_log_error:
            best, best_x = Fit(SS(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)),
                                  np.zeros((1, 1))), order, err), res.x
    assert best is not None and best_x is not None
    best.ss = to_ss(best_x, order)
    return best


def fit_auto(omega: np.ndarray, mag: np.ndarray, max_order: int = 4, rel_gain: float = 0.25,
             weight: np.ndarray | None = None) -> Fit:
    """The lowest order (0 … max_order) whose RMS log error is no more than the best one's
    plus `rel_gain` (in ln units, 0.25 ≈ 28 %): more states only where they buy accuracy."""
    fits = [fit_magnitude(omega, mag, n, weight) for n in range(max_order + 1)]
    best = min(f.rms_log_error for f in fits)
    return next(f for f in fits if f.rms_log_error <= best + rel_gain)


def invert(h: SS) -> SS:
    """H⁻¹ of a biproper H (D invertible): (A − B D⁻¹ C, B D⁻¹, −D⁻¹ C, D⁻¹)."""
    di = np.linalg.inv(h.d)
    return SS(h.a - h.b @ di @ h.c, h.b @ di, -di @ h.c, di)
