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
    rms_log_error: float  # RMS of ln|H| − ln(target) over the fitted frequencies (weighted
    # by `weight` when one is given)
    x: np.ndarray | None = None  # the parameters (log gain, log corners, log dampings)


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


def response(x: np.ndarray, order: int, omega: np.ndarray) -> np.ndarray:
    """H(jω) (complex) of the parameters x."""
    k, secs = _sections(x, order)
    s = 1j * omega
    out = np.full(len(omega), k, dtype=complex)
    for num, den in secs:
        out *= np.polyval(num, s) / np.polyval(den, s)
    return out


def n_params(order: int) -> int:
    return 1 + 4 * (order // 2) + 2 * (order % 2)


def bounds(order: int, corner_range: tuple[float, float] | None = None,
           zeta_min: float = 1e-3, zeta_max: float = 5.0) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of the parameters x (log gain free)."""
    n_par = n_params(order)
    lo = np.full(n_par, -np.inf)
    hi = np.full(n_par, np.inf)
    corners_at = [1 + j * 4 + off for j in range(order // 2) for off in (0, 2)]
    if order % 2:
        corners_at += [n_par - 2, n_par - 1]
    if corner_range is not None:
        lo[corners_at] = math.log(corner_range[0])
        hi[corners_at] = math.log(corner_range[1])
    for j in range(order // 2):
        for off in (2, 4):
            lo[j * 4 + off] = math.log(zeta_min)
            hi[j * 4 + off] = math.log(zeta_max)
    return lo, hi


def to_ss(x: np.ndarray, order: int) -> SS:
    k, secs = _sections(x, order)
    sys = SS(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[k]]))
    for num, den in secs:
        sys = series(sys, tf_ss(num, den))
    return sys


def fit_magnitude(omega: np.ndarray, mag: np.ndarray, order: int,
                  weight: np.ndarray | None = None, zeta_max: float = 5.0,
                  corner_range: tuple[float, float] | None = None,
                  x_start: np.ndarray | None = None, random_starts: int = 5,
                  zeta_min: float = 1e-3) -> Fit:
    """Fit |H(jω)| ≈ mag (> 0) with a stable minimum-phase biproper H of `order`.

    `weight` (≥ 0 per frequency) weights the squared log error; `corner_range` (rad/s)
    bounds every corner frequency (no corner far outside the data: a D scale's pole at
    1e-6 or 1e6 rad/s only worsens the conditioning of the scaled plant); `x_start` (the
    `x` of an earlier fit of the same order) is tried first, then `random_starts` more.
    Dampings lie in [zeta_min, zeta_max]: a D scale's resonance narrower than the grid's
    spacing would be fitted between the points and seen by the H∞ step."""
    logm = np.log(np.maximum(mag, 1e-300))
    wts = np.ones_like(omega) if weight is None else weight
    wn = wts / np.sum(wts)

    def error(lm: np.ndarray) -> float:
        return float(np.sqrt(np.sum(wn * (lm - logm) ** 2)))

    k0 = float(np.exp(np.sum(wn * logm)))
    if order == 0:
        k = float(np.exp(np.sum(wts * logm) / np.sum(wts)))
        return Fit(SS(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[k]])),
                   0, error(np.full(len(omega), math.log(k))), np.array([math.log(k)]))
    lo, hi = math.log(omega[0]), math.log(omega[-1])
    n_par = n_params(order)
    if corner_range is None:  # unbounded corners let the solver try exp(800): overflow
        corner_range = (omega[0] * 1e-6, omega[-1] * 1e6)
    bounds_lo, bounds_hi = bounds(order, corner_range, zeta_min, zeta_max)
    best: Fit | None = None
    best_x: np.ndarray | None = None
    rng = np.random.default_rng(1)
    starts = [np.linspace(lo, hi, 2 * order + 2)[1:-1]] + [
        np.sort(rng.uniform(lo, hi, 2 * order)) for _ in range(random_starts)]
    x0s: list[np.ndarray] = [] if x_start is None else [np.asarray(x_start, dtype=float)]
    for corners in starts:
        x0 = np.zeros(n_par)
        x0[0] = math.log(k0)
        i, c = 1, 0
        for _ in range(order // 2):
            z0 = math.log(max(0.5, zeta_min))
            x0[i:i + 4] = [corners[c], z0, corners[c + 1], z0]
            i, c = i + 4, c + 2
        if order % 2:
            x0[i:i + 2] = [corners[c], corners[c + 1]]
        x0s.append(x0)

    def resid(x: np.ndarray) -> np.ndarray:
        return np.sqrt(wts) * (_log_mag(x, order, omega) - logm)

    for x0 in x0s:
        x0 = np.clip(x0, bounds_lo + 1e-9, bounds_hi - 1e-9)
        res = least_squares(resid, x0, bounds=(bounds_lo, bounds_hi), max_nfev=400 * n_par)
        err = error(_log_mag(res.x, order, omega))
        if best is None or err < best.rms_log_error:
            best, best_x = Fit(SS(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)),
                                  np.zeros((1, 1))), order, err), res.x
    assert best is not None and best_x is not None
    best.ss = to_ss(best_x, order)
    best.x = best_x
    return best


def fit_auto(omega: np.ndarray, mag: np.ndarray, max_order: int = 4, rel_gain: float = 0.25,
             weight: np.ndarray | None = None,
             corner_range: tuple[float, float] | None = None, zeta_min: float = 1e-3) -> Fit:
    """The lowest order (0 … max_order) whose RMS log error is no more than the best one's
    plus `rel_gain` (in ln units, 0.25 ≈ 28 %): more states only where they buy accuracy."""
    fits = [fit_magnitude(omega, mag, n, weight, corner_range=corner_range, zeta_min=zeta_min)
            for n in range(max_order + 1)]
    best = min(f.rms_log_error for f in fits)
    return next(f for f in fits if f.rms_log_error <= best + rel_gain)


def invert(h: SS) -> SS:
    """H⁻¹ of a biproper H (D invertible): (A − B D⁻¹ C, B D⁻¹, −D⁻¹ C, D⁻¹)."""
    di = np.linalg.inv(h.d)
    return SS(h.a - h.b @ di @ h.c, h.b @ di, -di @ h.c, di)
