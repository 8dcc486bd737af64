"""Dense state-space products of a block, x' = A x + B u and y = C x + D u, in SX or as loops.

CasADi SX scalarises a matrix product into one C statement per multiply-add: an order-n
controller becomes ~n² lines of straight-line C, and gcc needs minutes for order 200.
Above `LOOP_ORDER_THRESHOLD` the products are instead one CasADi MX function of their own
(`sewt_<block>_ss`), called from the block's SX expression through a call node that is never
inlined. CasADi generates it as `casadi_mtimes_dense` loops over `static const` arrays, so
the C grows with the matrix *data* (compiled in a blink), not with the expression.

Why it stays bit-exact (docs/proof.md, "The loop path"): CasADi evaluates that call node with
the same runtime routine it prints into the C (`casadi_mtimes_dense`): each element starts at
+0.0 and receives its products in column order k = 0, 1, …, n−1, one rounded multiply and one
rounded add at a time, then `Ax + Bu` is one elementwise add. With `-ffp-contract=off` the
compiler may neither fuse nor reorder any of them, so C and CasADi do the same IEEE-754
operations in the same order.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

# At or below this order the products stay scalar SX (byte-identical to earlier output, and
# a few per cent faster per step); above it, loops. Measured by bench/scale.py (docs/proof.md):
# SX build time grows ~n² in gcc (order 64: ~4 s, 100: ~14 s on this VM), loops stay < 1 s.
LOOP_ORDER_THRESHOLD = 64


def use_loops(order: int) -> bool:
    """The automatic choice: loops over constant arrays above the threshold."""
    return order > LOOP_ORDER_THRESHOLD


def _dm(matrix: np.ndarray) -> ca.DM:
    """A structurally dense constant: every entry stored, zeros too, so CasADi picks the
    dense product routine whatever the values."""
    rows, cols = matrix.shape
    return ca.DM(ca.Sparsity.dense(rows, cols), np.asarray(matrix, dtype=float).ravel(order="F"))


def loop_function(name: str, a: np.ndarray, b: np.ndarray, c: np.ndarray,
                  d: np.ndarray) -> ca.Function:
    """(x, u) -> (A x + B u, C x + D u) as an MX function, generated as loops."""
    n, m = b.shape
    x, u = ca.MX.sym("x", n), ca.MX.sym("u", m)
    x_next = ca.mtimes(_dm(a), x) + ca.mtimes(_dm(b), u)
    y = ca.mtimes(_dm(c), x) + ca.mtimes(_dm(d), u)
    return ca.Function(f"sewt_{name}_ss", [x, u], [x_next, y], ["x", "u"], ["x_next", "y"],
                       {"never_inline": True})


def products(name: str, a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray,
             x: ca.SX, u: ca.SX) -> tuple[ca.SX, ca.SX]:
    """A x + B u and C x + D u for the SX symbols x, u: scalar SX up to the threshold, a call
    of `loop_function` above it."""
    if use_loops(a.shape[0]):
        x_next, y = loop_function(name, a, b, c, d)(x, u)
        return x_next, y
    return (ca.mtimes(ca.DM(a), x) + ca.mtimes(ca.DM(b), u),
            ca.mtimes(ca.DM(c), x) + ca.mtimes(ca.DM(d), u))
