"""The placeholder inner-loop design, shipped until a synthesised one replaces it.

Not a robust design: a hand-built controller of the same shape that shows the paper's
allocation. Tracking: feed-forward of M_x,cmd plus a leaky integral of the moment error,
allocated 1 : 1 : ½ : ½ (inner flaps twice the outer ones); GLA: a band-pass around the
first bending mode (8.5 Hz) on the mean tip acceleration, to the outer flaps only.
Run `python -m sewt.codegen.placeholder_design` to rewrite the shipped file.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import cont2discrete

from sewt.codegen.design_file import PLACEHOLDER, Design

ALLOCATION = np.array([1.0, 1.0, 0.5, 0.5])
ASSUMED_ROLL_EFFECTIVENESS_NM_RAD = -20.0  # dM_x,WT/dδ per flap; flaps up (δ < 0) roll right
TS_S = 0.001


def make() -> Design:
    total = ASSUMED_ROLL_EFFECTIVENESS_NM_RAD * ALLOCATION.sum()
    alloc = ALLOCATION / total  # rad per N·m
    ki_1_s, leak = 10.0, 0.999
    w, zeta, k_gla = 2 * np.pi * 8.5, 0.5, 0.002
    bp_a = np.array([[0.0, 1.0], [-w * w, -2 * zeta * w]])
    bp_b = np.array([[0.0], [1.0]])
    bp_c = np.array([[0.0, 2 * zeta * w * k_gla]])
    ad, bd, cd, dd, _ = cont2discrete((bp_a, bp_b, bp_c, np.zeros((1, 1))), TS_S, "bilinear")

    a = np.zeros((3, 3))
    b = np.zeros((3, 6))
    c = np.zeros((4, 3))
    d = np.zeros((4, 6))
    a[0, 0] = leak
    b[0, 0], b[0, 1] = TS_S, -TS_S
    a[1:, 1:] = ad
    b[1:, 4] = b[1:, 5] = 0.5 * bd[:, 0]
    c[:, 0] = ki_1_s * alloc
    d[:, 0] = alloc
    for flap in (2, 3):  # outer flaps 3 and 4 carry GLA
        c[flap, 1:] = cd[0]
        d[flap, 4] = d[flap, 5] = 0.5 * dd[0, 0]
    return Design(
        name="placeholder",
        placeholder=True,
        description=__doc__.splitlines()[0] if __doc__ else "",
        ts_s=TS_S,
        a=a, b=b, c=c, d=d,
        metadata={"method": "hand-built placeholder, not synthesised",
                  "assumed_roll_effectiveness_nm_rad": ASSUMED_ROLL_EFFECTIVENESS_NM_RAD,
                  "allocation": ALLOCATION.tolist()},
    )


if __name__ == "__main__":
    make().save(PLACEHOLDER)
    print(f"wrote {PLACEHOLDER}")
