"""`sewt analyze`: linear analysis of the whole closed loop (closed_loop.py) — margins at
the flap inputs, stability over an envelope of wings, gust-frequency sweep of the GLA.

Disk margins (balanced, σ = 0) at the four flap inputs, the loop broken where the flap
commands enter the delay line: L = −G_ol, S = (I + L)⁻¹; a perturbation (1 + δ/2)/(1 − δ/2)
with |δ| < α in every channel is tolerated iff α < 1/μ(S − I/2) at every frequency.
Simultaneous: μ for four independent complex scalars (D-scaled upper bound, so the margin
reported is guaranteed); loop at a time: one channel broken, the others closed. A disk
of size α holds the gains [(2 − α)/(2 + α), (2 + α)/(2 − α)] and phases ±2 atan(α/2).
Common gain margin: the same real factor on all four flaps, by bisection on the spectral
radius. Envelope: airspeed, flap effectiveness, first bending frequency, structural damping
and delay varied together on a full grid (a wing built from a parameter file; a user's
state space gets the effectiveness and delay axes only).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from sewt.codegen.chain import Definitions
from sewt.codegen.synthesis import closed_loop as cl
from sewt.codegen.synthesis import hinf, robust
from sewt.host.wing.model import WingModel, from_params

HZ = 2 * math.pi


@dataclass(frozen=True)
class Envelope:
    airspeed_m_s: tuple[float, ...] = (20.0, 25.0, 30.0, 35.0, 40.0)
    flap_effectiveness: tuple[float, ...] = (0.5, 0.7, 1.0, 1.4, 1.7, 2.0)
    bending_frequency_factor: tuple[float, ...] = (0.8, 1.0, 1.2)
    damping_factor: tuple[float, ...] = (0.0, 1.0, 2.0)
    delay_s: tuple[float, ...] = (0.001, 0.002, 0.0035, 0.005)


@dataclass(frozen=True)
class Acceptance:
    """What a default design must meet (issue 11)."""

    disk_margin_simultaneous_db: float = 6.0
    gla_amplification_max: float = 1.2
    gla_reduction_at_design_hz: float = 0.66
    torsion_change_max: float = 0.20
    gla_flap_limit_deg: float = 8.0  # scenario 3's gla_flap_peak_deg bound


GLA_DESIGN_HZ = 8.5
GLA_REPORT_HZ = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 8.5, 9.0, 10.0, 11.0, 12.0, 14.0, 16.0,
                 18.0, 20.0)


def _gm_db(alpha: float) -> float:
    return 20 * math.log10((2 + alpha) / (2 - alpha)) if alpha < 2 else math.inf


def _pm_deg(alpha: float) -> float:
    return math.degrees(2 * math.atan(alpha / 2))


def margin_grid(ts_s: float, n: int = 400) -> np.ndarray:
    return np.logspace(math.log10(0.05), math.log10(0.999 * math.pi / ts_s), n)


def disk_margins(lin: cl.ChainLin, lw: cl.LiftedWing, ts_s: float,
                 omega: np.ndarray | None = None) -> dict[str, Any]:
    omega = margin_grid(ts_s) if omega is None else omega
    open_loop = cl.close(lin, lw, feedback=False)
    g = open_loop.freqresp(omega, ts_s, cl.Loop.Z_FLAP, cl.Loop.W_DFLAP)
    eye = np.eye(4)
    mats = [np.linalg.inv(eye - gk) - eye / 2 for gk in g]
    mu_sim, i_sim = robust.mu_upper_peak(mats)
    at_sim = omega[i_sim]
    peak_i = np.zeros(4)
    for gk in g:
        ell = -gk
        for i in range(4):
            r = [j for j in range(4) if j != i]
            li = ell[i, i] - ell[i, r] @ np.linalg.solve(np.eye(3) + ell[np.ix_(r, r)],
                                                          ell[r, i])
            peak_i[i] = max(peak_i[i], abs(1 / (1 + li) - 0.5))
    alpha = 1 / mu_sim
    per_flap = [{"flap": i + 1, "disk_alpha": float(1 / peak_i[i]),
                 "gain_margin_db": _gm_db(1 / peak_i[i]),
                 "phase_margin_deg": _pm_deg(1 / peak_i[i])} for i in range(4)]
    return {
        "disk_margin_simultaneous_db": _gm_db(alpha),
        "disk_margin_simultaneous_deg": _pm_deg(alpha),
        "disk_margin_simultaneous_alpha": float(alpha),
        "disk_margin_simultaneous_critical_hz": float(at_sim / HZ),
        "disk_margin_loop_at_a_time_db": min(m["gain_margin_db"] for m in per_flap),
        "disk_margins_loop_at_a_time": per_flap,
    }


def common_gain_margin(lin: cl.ChainLin, lw: cl.LiftedWing, k_max: float = 100.0,
                       rel_tol: float = 1e-3) -> dict[str, float]:
    """The largest range [k_lo, k_hi] ∋ 1 of one real gain on all flaps keeping the loop
    stable (bisection; the ends are capped at 1/k_max and k_max)."""
    def stable(k: float) -> bool:
        return cl.close(lin, lw, flap_gain=k).spectral_radius() < 1.0

    def edge(lo: float, hi: float, up: bool) -> float:
        # invariant: the stable end is `lo` if up else `hi`
        while abs(math.log(hi / lo)) > rel_tol:
            mid = math.sqrt(lo * hi)
            if stable(mid) == up:
                lo = mid
            else:
                hi = mid
        return lo if up else hi

    hi = k_max if stable(k_max) else edge(1.0, k_max, up=True)
    lo = 1 / k_max if stable(1 / k_max) else edge(1 / k_max, 1.0, up=False)
    return {"common_gain_margin_db": 20 * math.log10(min(hi, 1 / lo)),
            "common_gain_range": [lo, hi],
            "common_gain_range_db": [20 * math.log10(lo), 20 * math.log10(hi)]}


def _wing_variant(wing: WingModel, airspeed: float, f_bend: float, damping: float,
                  ) -> WingModel:
    prm = wing.params
    assert prm is not None
    modes = []
    for i, m in enumerate(prm.structure.modes):
        first = i == _first_bending(wing)
        modes.append(m.model_copy(update={
            "frequency_hz": m.frequency_hz * (f_bend if first else 1.0),
            "damping_ratio": m.damping_ratio * damping}))
    new = prm.model_copy(update={
        "flow": prm.flow.model_copy(update={"velocity_m_s": airspeed}),
        "structure": prm.structure.model_copy(update={"modes": modes})})
    return from_params(new, wing.source)


def _first_bending(wing: WingModel) -> int:
    assert wing.params is not None
    return next(i for i, m in enumerate(wing.params.structure.modes)
                if m.kind == "bending" and m.index == 1)


def envelope(lin: cl.ChainLin, wing: WingModel, ts_s: float, env: Envelope | None = None,
             ) -> dict[str, Any]:
    env = env or Envelope()
    physical = wing.params is not None
    speeds = env.airspeed_m_s if physical else (None,)
    bends = env.bending_frequency_factor if physical else (1.0,)
    damps = env.damping_factor if physical else (1.0,)
    points = 0
    unstable: list[dict[str, Any]] = []
    worst = 0.0
    for v, fb, dz in itertools.product(speeds, bends, damps):
        w = wing if v is None else _wing_variant(wing, v, fb, dz)
        for delay in env.delay_s:
            lw = cl.lift_wing(w, ts_s, delay)
            for eff in env.flap_effectiveness:
                rho = cl.close(lin, lw, flap_gain=eff).spectral_radius()
                points += 1
                worst = max(worst, rho)
                if rho >= 1.0:
                    unstable.append({
                        "airspeed_m_s": v if v is not None else None,
                        "flap_effectiveness": eff, "bending_frequency_factor": fb,
                        "damping_factor": dz, "delay_s": delay, "spectral_radius": rho})
    return {"envelope_points": points, "envelope_unstable_points": len(unstable),
            "envelope_unstable": unstable, "envelope_worst_spectral_radius": worst,
            "envelope_axes": {
                "airspeed_m_s": list(speeds) if physical else "not varied (user state space)",
                "flap_effectiveness": list(env.flap_effectiveness),
                "bending_frequency_factor": list(bends), "damping_factor": list(damps),
                "delay_s": list(env.delay_s)}}


# the wings off the design point on which the GLA's performance is reported (not accepted:
# issue 11's GLA checks are the nominal wing's); the first bending mode ±20 % and the ends
# of the airspeed range, one factor at a time
GLA_OFF_NOMINAL = (("bending x0.8", None, 0.8), ("bending x1.2", None, 1.2),
                   ("20 m/s", 20.0, 1.0), ("40 m/s", 40.0, 1.0))


def gla_off_nominal(lin: cl.ChainLin, wing: WingModel, ts_s: float) -> dict[str, Any]:
    """The GLA sweep on the wings of GLA_OFF_NOMINAL (a parameter-file wing only): how
    much of the 8.5 Hz reduction is left when the wing is not the one it was tuned on."""
    if wing.params is None:
        return {}
    rows = []
    for name, airspeed, f_bend in GLA_OFF_NOMINAL:
        v = airspeed if airspeed is not None else wing.params.flow.velocity_m_s
        sweep = gla_sweep(lin, cl.lift_wing(_wing_variant(wing, v, f_bend, 1.0), ts_s), ts_s)
        rows.append({"wing": name, "airspeed_m_s": v, "bending_frequency_factor": f_bend,
                     "gla_reduction_design_hz": sweep["gla_reduction_design_hz"],
                     "gla_amplification_max": sweep["gla_amplification_max"],
                     "gla_amplification_max_at_hz": sweep["gla_amplification_max_at_hz"]})
    return {"gla_off_nominal": rows,
            "gla_reduction_off_nominal_min": min(r["gla_reduction_design_hz"] for r in rows),
            "gla_amplification_off_nominal_max": max(r["gla_amplification_max"] for r in rows)}


def gla_sweep(lin: cl.ChainLin, lw: cl.LiftedWing, ts_s: float,
              f_lo_hz: float = 1.0, f_hi_hz: float = 20.0, n: int = 300) -> dict[str, Any]:
    """Closed-loop (controller and GLA on, outer loop closed) over open-loop (controller
    off, flaps neutral) gust response amplitudes of M_x,WT and the wing-root moments."""
    f = np.unique(np.concatenate([np.logspace(math.log10(f_lo_hz), math.log10(f_hi_hz), n),
                                  GLA_REPORT_HZ]))
    omega = HZ * f
    rows = [cl.Loop.Z_MX, cl.Loop.Z_MWRX, cl.Loop.Z_MWRY]
    closed = np.abs(cl.close(lin, lw).freqresp(omega, ts_s, rows, [cl.Loop.W_GUST])[:, :, 0])
    opened = np.abs(cl.close(lin, lw, feedback=False).freqresp(
        omega, ts_s, rows, [cl.Loop.W_GUST])[:, :, 0])
    ratio = closed / opened
    i_max = int(np.argmax(ratio[:, 0]))
    i_t = int(np.argmax(ratio[:, 2]))
    at = {float(h): int(np.argmin(np.abs(f - h))) for h in GLA_REPORT_HZ}
    i_d = at[GLA_DESIGN_HZ]
    return {
        "gla_amplification_max": float(ratio[i_max, 0]),
        "gla_amplification_max_at_hz": float(f[i_max]),
        "gla_reduction_at_hz": {f"{h:g}": float(1 - ratio[i, 0]) for h, i in at.items()},
        "gla_reduction_design_hz": float(1 - ratio[i_d, 0]),
        "bending_reduction_design_hz": float(1 - ratio[i_d, 1]),
        "torsion_change_design_hz": float(ratio[i_d, 2] - 1),
        "torsion_change_max": float(ratio[i_t, 2] - 1),
        "torsion_change_max_at_hz": float(f[i_t]),
        "torsion_change_at_hz": {f"{h:g}": float(ratio[i, 2] - 1) for h, i in at.items()},
        # the largest torsion over the band, closed over open: the design-load view. The
        # open loop's torsion is least near the first mode (0.16 N·m at 8.5 Hz against
        # 0.35 at 1 Hz on the shipped wing), so a rise there can leave the peak unchanged
        "torsion_peak_change": float(closed[:, 2].max() / opened[:, 2].max() - 1),
        "torsion_peak_closed_at_hz": float(f[int(np.argmax(closed[:, 2]))]),
    }


def analyze(defs: Definitions, wing: WingModel, env: Envelope | None = None,
            acceptance: Acceptance | None = None) -> dict[str, Any]:
    ts = defs.config.timing.ts_s
    acc = acceptance or Acceptance()
    lin = cl.linearize_chain(defs)
    lw = cl.lift_wing(wing, ts)
    loop = cl.close(lin, lw)
    rho = loop.spectral_radius()
    out: dict[str, Any] = {
        "design": defs.design.name, "design_sha256": defs.design.sha256,
        "wing": wing.source, "wing_sha256": wing.digest(),
        "spectral_radius": rho, "stable": bool(rho < 1.0),
        "loop_states": len(loop.loop_states()),
    }
    if rho < 1.0:
        out |= disk_margins(lin, lw, ts)
        out |= common_gain_margin(lin, lw)
        out |= gla_sweep(lin, lw, ts)
        out |= gla_off_nominal(lin, wing, ts)
    out |= envelope(lin, wing, ts, env)
    checks = {
        "stable": out["stable"],
        "envelope_stable": out["envelope_unstable_points"] == 0,
        "disk_margin_simultaneous": out.get("disk_margin_simultaneous_db", -math.inf)
        >= acc.disk_margin_simultaneous_db,
        "gla_amplification": out.get("gla_amplification_max", math.inf)
        <= acc.gla_amplification_max,
        "gla_reduction": out.get("gla_reduction_design_hz", -math.inf)
        >= acc.gla_reduction_at_design_hz,
        "torsion": out.get("torsion_change_design_hz", math.inf) <= acc.torsion_change_max,
    }
    # whether any controller can meet the reduction and torsion targets together on this
    # wing within the flap limit (scenario 3's gust): says why a torsion check fails
    bound = gla_flap_bound(wing, acc.gla_reduction_at_design_hz, 1 + acc.torsion_change_max,
                           gust_m_s=wing.gust_amplitude_m_s)
    out["torsion_gla_flap_bound_deg"] = bound
    out["torsion_target_feasible"] = bound <= acc.gla_flap_limit_deg
    out |= gla_torsion_trade(wing, acc.gla_reduction_at_design_hz, 1 + acc.torsion_change_max,
                             acc.gla_flap_limit_deg)
    out["gla_flap_limit_deg"] = acc.gla_flap_limit_deg
    out["gla_reduction_goal"] = acc.gla_reduction_at_design_hz
    out["torsion_change_goal"] = acc.torsion_change_max
    out["checks"] = checks
    out["accepted"] = all(checks.values())
    return out


def gla_torsion_trade(wing: WingModel, reduction: float, torsion_cap: float,
                      flap_limit_deg: float) -> dict[str, float]:
    """What any controller can have on this wing within the GLA flap limit, when the
    reduction and torsion goals cannot both be met (`gla_flap_bound`): the least torsion
    rise with the full reduction, and the largest reduction with the torsion cap. The two
    ends of the trade a re-scoped goal would pick from."""
    def within(red: float, cap: float) -> bool:
        bound = gla_flap_bound(wing, red, cap, gust_m_s=wing.gust_amplitude_m_s, starts=2)
        return bound <= flap_limit_deg

    most_cap, most_red = 4.0, 0.999  # torsion ×4: beyond it the trade is not worth reporting
    # both by hinf.bisect_gamma (the smallest feasible value above an infeasible one): the
    # least cap directly, the largest reduction as the smallest shortfall from most_red
    least = (hinf.bisect_gamma(lambda c: within(reduction, c), 0.0, most_cap, 1e-3) - 1.0
             if within(reduction, most_cap) else math.inf)
    most = (most_red if within(most_red, torsion_cap) else most_red - hinf.bisect_gamma(
        lambda short: within(most_red - short, torsion_cap), 0.0, most_red, 1e-3))
    return {"torsion_change_least_at_gla_reduction": least,
            "gla_reduction_most_at_torsion_cap": most}


def gla_flap_bound(wing: WingModel, reduction: float, torsion_cap: float,
                   gust_m_s: float = 0.5, f_hz: float = GLA_DESIGN_HZ,
                   flaps: tuple[int, ...] = (0, 1, 2, 3), starts: int = 4) -> float:
    """The smallest largest-flap amplitude [°] with which any controller can reduce M_x,WT by
    `reduction` against the gust at `f_hz` while keeping the wing-root torsion within
    `torsion_cap` × the open loop's: at one frequency the closed loop is the open loop plus
    the flaps' contribution, whatever the controller, so this is a bound for every design.
    Minimise t subject to |δ_i| ≤ t and the two moment constraints over the complex flap
    amplitudes δ: a convex problem (second-order cones), so the local minimum SLSQP finds in
    this smooth epigraph form is the global one (several starts all the same)."""
    from scipy.optimize import minimize

    h = wing.freqresp(np.array([HZ * f_hz]))[0]
    gb, gt = h[0, 4] * gust_m_s, h[6, 4] * gust_m_s
    fb, ft = h[0, list(flaps)], h[6, list(flaps)]
    n = len(flaps)

    def amp(x: np.ndarray) -> np.ndarray:
        return x[:n] + 1j * x[n:2 * n]

    cons = [{"type": "ineq", "fun": lambda x: x[-1] ** 2 - np.abs(amp(x)) ** 2},
            {"type": "ineq",
             "fun": lambda x: ((1 - reduction) * abs(gb)) ** 2 - abs(gb + fb @ amp(x)) ** 2},
            {"type": "ineq",
             "fun": lambda x: (torsion_cap * abs(gt)) ** 2 - abs(gt + ft @ amp(x)) ** 2}]
    best = math.inf
    for s in range(starts):
        x0 = np.r_[np.random.default_rng(s).normal(size=2 * n) * 0.1, 0.3]
        r = minimize(lambda x: float(x[-1]), x0, constraints=cons, method="SLSQP",
                     options={"maxiter": 500, "ftol": 1e-12})
        if r.success and all(np.all(c["fun"](r.x) >= -1e-9) for c in cons):
            best = min(best, float(r.x[-1]))
    return math.degrees(best)
