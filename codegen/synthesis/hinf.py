"""H∞ synthesis through slycot's SB10FD at a fixed γ, with our own γ search and checks.

PITFALLS.md: control.hinfsyn (SB10AD from γ₀ = 1e100) returned a destabilising controller
for a plant of this size. Here γ is searched by bisection over SB10FD calls; a γ counts as
achieved only if the controller exists, the closed loop is stable and the recomputed peak
gain is below γ. The returned controller is synthesised at `margin` × the smallest γ found.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import control as ct
import numpy as np
from slycot import sb10fd
from slycot.exceptions import SlycotArithmeticError

from sewt.codegen.synthesis.lti import SS, lft_lower


@dataclass
class HinfResult:
    k: SS
    gamma: float          # γ the controller was synthesised at
    gamma_min: float      # smallest γ found feasible by the search
    norm: float           # recomputed closed-loop peak gain on the grid
    closed_loop: SS


def controller_at(p: SS, nmeas: int, ncon: int, gamma: float) -> SS | None:
    n, m = p.b.shape
    np_ = p.c.shape[0]
    try:
        ak, bk, ck, dk, _ = sb10fd(n, m, np_, ncon, nmeas, gamma, p.a, p.b, p.c, p.d)
    except SlycotArithmeticError:
        # INFO > 0: γ too small (no admissible controller) or a Riccati / SVD failure at this
        # γ. A SlycotParameterError (INFO < 0) is a bug in the call and must propagate.
        return None
    return SS(np.asarray(ak), np.asarray(bk), np.asarray(ck), np.asarray(dk))


def check(p: SS, k: SS, nmeas: int, ncon: int, omega: np.ndarray) -> tuple[bool, float, SS]:
    cl = lft_lower(p, k, nmeas, ncon)
    if not cl.is_stable():
        return False, float("inf"), cl
    return True, hinf_norm(cl), cl


def hinf_norm(sys: SS) -> float:
    """H∞ norm by SLICOT AB13DD (through python-control), independent of the synthesis."""
    return float(ct.norm(ct.ss(sys.a, sys.b, sys.c, sys.d), "inf"))


def bisect_gamma(feasible: Callable[[float], bool], lo: float, hi: float,
                 rel_tol: float) -> float:
    """The smallest γ found feasible, to `rel_tol`, between an infeasible `lo` and a
    feasible `hi`."""
    while hi - lo > rel_tol * hi:
        mid = 0.5 * (lo + hi)
        if feasible(mid):
            hi = mid
        else:
            lo = mid
    return hi


def synthesize(
    p: SS, nmeas: int, ncon: int, omega: np.ndarray, margin: float = 1.1,
    rel_tol: float = 0.01, max_iter: int = 40,
) -> HinfResult:
    verified: dict[float, SS] = {}

    def feasible(g: float) -> bool:
        k = controller_at(p, nmeas, ncon, g)
        if k is None:
            return False
        ok, norm, _ = check(p, k, nmeas, ncon, omega)
        if ok and norm <= g * 1.0001:
            verified[g] = k
            return True
        return False

    hi = 1.0
    for _ in range(max_iter):
        if feasible(hi):
            break
        hi *= 2.0
    else:
        raise RuntimeError("H∞ synthesis: no stabilising controller found up to γ = "
                           f"{hi:g}; check the generalised plant's assumptions")
    hi = bisect_gamma(feasible, 0.0, hi, rel_tol)
    gamma = margin * hi
    k = controller_at(p, nmeas, ncon, gamma)
    ok, norm, cl = check(p, k, nmeas, ncon, omega) if k is not None else (False, 0.0, None)
    if not ok or cl is None:
        # SB10FD is not monotonic in γ on ill-conditioned (D-scaled) plants: fall back to
        # the controller verified at the smallest feasible γ
        gamma, k = hi, verified[hi]
        ok, norm, cl = check(p, k, nmeas, ncon, omega)
    return HinfResult(k, gamma, hi, norm, cl)
