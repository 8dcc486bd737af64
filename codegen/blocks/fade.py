"""Fade-in after engagement (docs/control_law.md), shared by the blocks that fade an input.

Polynomial only (no transcendental function), so the step stays bit-exact with any libm.
"""

import casadi as ca


def smoothstep(f: ca.SX) -> ca.SX:
    """3f² − 2f³: 0 → 1 with zero slope at both ends (f in [0, 1])."""
    return f * f * (3.0 - 2.0 * f)


def fade_next(fade: ca.SX, engaged: ca.SX, increment: ca.SX) -> ca.SX:
    """A fade state: 0 while not engaged, then up by `increment` per step to 1."""
    return ca.if_else(engaged, ca.fmin(fade + increment, 1.0), 0.0)
