"""The whole 1 kHz loop as one linear discrete system: the chained model, linearised from its
CasADi definition, closed with the wing as the SIL flies it.

Chain (codegen/chain.py): x_c+ = f(x_c, u), flaps = g(x_c, u), u = [stick, ctrl, gla, raw DAQ
counts]; linearised by CasADi's own jacobians at the trim point (controller and GLA on,
stick zero, zero measurements, state run to rest). Raw counts are (y − offset)/scale, so
the DAQ enters with 1/scale.

Wing, lifted to the 1 kHz step as the SIL runs it (host/sil/runner.py): exact ZOH at 3 kHz;
the model at step k gets the mean of the three samples of interval k−1; a flap command of
step k reaches the wing after the transport delay and the PWM latch. The latch (560 Hz,
newest pulse at each period edge) is a periodic sample-and-hold, not LTI; it is taken as
its mean extra age over an ideal 1 kHz hold, one period of the 3 kHz grid per 1/3 ms:
PWM_LATCH_SUBSTEPS = 3 (≈ 1 ms: half the 1.79 ms period held, plus the command's age at
the edge, minus the ideal hold's own third). The test suite checks the lifted loop against
a SIL run of the real blocks.

State of the closed loop: [x_wing, m (mean measured of the last interval, 5),
f_1..f_Q (flap commands of the last Q steps, 4 each), x_chain].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.linalg import expm

from sewt.codegen.chain import MODEL_INPUTS, Definitions
from sewt.host.wing.model import WingModel

SUBSTEPS = 3  # DAQ samples (3 kHz) per 1 ms step
PWM_LATCH_SUBSTEPS = 3
RAW = slice(3, 8)  # raw DAQ inputs of the chained model
DAQ = ["balance_mx", "acc1", "acc2", "acc3", "acc4"]


@dataclass
class ChainLin:
    """The chained step linearised: x+ = a x + b u, y = c x + d u (u, y as the model's)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    x_trim: np.ndarray
    inputs: list[str]
    outputs: list[str]
    daq_gain: np.ndarray  # counts per SI unit for the five measured channels

    def out(self, name: str) -> int:
        return self.outputs.index(name)


def trim_inputs() -> np.ndarray:
    u = np.zeros(len(MODEL_INPUTS))
    u[1] = u[2] = 1.0  # controller and GLA engaged
    return u


def linearize_chain(defs: Definitions, settle_steps: int = 11000,
                    x_guess: np.ndarray | None = None) -> ChainLin:
    """`x_guess`: a trim state to try first (a previous linearisation's of the same chain
    layout); used only if the model is exactly at rest there, else the chain is settled."""
    model = defs.model
    p = np.array(model.param_values(), dtype=float)
    daq = defs.config.daq
    scale = np.array([getattr(daq, ch).scale for ch in DAQ])
    offset = np.array([getattr(daq, ch).offset for ch in DAQ])
    u0 = trim_inputs()
    u0[RAW] = -offset / scale
    x = np.array(model.initial_state(), dtype=float)
    if x_guess is not None and x_guess.shape == x.shape:
        x_next = np.asarray(model.function(x_guess, u0, p)[0], dtype=float).reshape(-1)
        if np.array_equal(x_next, x_guess):
            x, settle_steps = x_guess.copy(), 0
    # engaged at rest: the fade-ins reach their trim (the longest allowed is 10 s; the loop
    # ends as soon as nothing changes)
    for _ in range(settle_steps):
        x_new = np.asarray(model.function(x, u0, p)[0], dtype=float).reshape(-1)
        if np.array_equal(x_new, x):
            break
        x = x_new
    xs = ca.SX.sym("x", len(x))
    us = ca.SX.sym("u", len(u0))
    xn, y = model.function(xs, us, p)
    jac = ca.Function("chain_jacobians", [xs, us], [ca.jacobian(xn, xs), ca.jacobian(xn, us),
                                         ca.jacobian(y, xs), ca.jacobian(y, us)])
    a, b, c, d = (np.array(m, dtype=float) for m in jac(x, u0))
    return ChainLin(a, b, c, d, x, [s.name for s in model.inputs],
                    [s.name for s in model.outputs], 1.0 / scale)


@dataclass
class LiftedWing:
    """The wing at the 1 kHz step: state [x_w, m, f_1..f_Q]; input v (the flap command of
    this step, into the delay line) and the gust (held over the step)."""

    a: np.ndarray
    b_v: np.ndarray
    b_g: np.ndarray
    n_wing: int
    q: int
    c_m: np.ndarray     # m (measured means handed to the next model step), 5 rows
    c_perf: np.ndarray  # [M_WR,x, M_WR,y] at the step


def lift_wing(wing: WingModel, ts_s: float, delay_s: float | None = None) -> LiftedWing:
    dt = ts_s / SUBSTEPS
    n = wing.n_states
    big = np.zeros((n + 5, n + 5))
    big[:n, :n] = wing.a * dt
    big[:n, n:] = wing.b * dt
    e = expm(big)
    ad, bd = e[:n, :n], e[:n, n:]
    bf, bg = bd[:, :4], bd[:, 4:5]
    delay = wing.delay_s if delay_s is None else delay_s
    dsub = round(delay / dt) + PWM_LATCH_SUBSTEPS
    qj = [math.ceil((dsub - j) / SUBSTEPS) for j in range(SUBSTEPS)]
    if min(qj) < 1:
        raise ValueError("lifted wing: a command must not reach the wing within its own step")
    q = max(qj)
    nx = n + 5 + 4 * q
    a = np.zeros((nx, nx))
    b_v = np.zeros((nx, 4))
    b_g = np.zeros((nx, 1))
    cm = wing.c[:5]
    # x_w after sub-step j: Φ_j x_w + Σ_i≤j Ad^(j−i) (Bf f_q_i + Bg g)
    phi = np.eye(n)
    acc_f = [np.zeros((n, 4)) for _ in range(q)]
    acc_g = np.zeros((n, 1))
    m_rows = np.zeros((5, nx))
    m_g = np.zeros((5, 1))
    for j in range(SUBSTEPS):
        phi = ad @ phi
        acc_f = [ad @ m for m in acc_f]
        acc_f[qj[j] - 1] = acc_f[qj[j] - 1] + bf
        acc_g = ad @ acc_g + bg
        m_rows[:, :n] += cm @ phi / SUBSTEPS
        for i in range(q):
            m_rows[:, n + 5 + 4 * i:n + 9 + 4 * i] += cm @ acc_f[i] / SUBSTEPS
        m_g += cm @ acc_g / SUBSTEPS
    a[:n, :n] = phi
    for i in range(q):
        a[:n, n + 5 + 4 * i:n + 9 + 4 * i] = acc_f[i]
    b_g[:n] = acc_g
    a[n:n + 5] = m_rows
    b_g[n:n + 5] = m_g
    b_v[n + 5:n + 9] = np.eye(4)
    for i in range(1, q):
        a[n + 5 + 4 * i:n + 9 + 4 * i, n + 5 + 4 * (i - 1):n + 5 + 4 * i] = np.eye(4)
    c_m = np.zeros((5, nx))
    c_m[:, n:n + 5] = np.eye(5)
    c_perf = np.zeros((2, nx))
    c_perf[:, :n] = wing.c[5:7]
    return LiftedWing(a, b_v, b_g, n, q, c_m, c_perf)


@dataclass
class Loop:
    """x+ = a x + b w, z = c x + d w; w = [d_flap (4), gust, stick], z = [flap cmd (4),
    M_x,WT, M_WR,x, M_WR,y, p, Φ]. d_flap adds to the flap command at the plant input."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    n_wing_lifted: int

    W_DFLAP = slice(0, 4)
    W_GUST = 4
    W_STICK = 5
    Z_FLAP = slice(0, 4)
    Z_MX, Z_MWRX, Z_MWRY, Z_P, Z_PHI = 4, 5, 6, 7, 8

    def loop_states(self) -> np.ndarray:
        """Indices of the states inside the feedback loop: all but pure reference
        integrators (a row of A equal to e_i, x_i+ = x_i + inputs: the pilot command's
        angle integrator at rest). Such a row makes A block triangular, so its eigenvalue 1
        is exact and the others are those of the remaining states."""
        n = self.a.shape[0]
        keep = [i for i in range(n) if not (self.a[i, i] == 1.0
                                            and np.count_nonzero(self.a[i]) == 1)]
        return np.array(keep, dtype=int)

    def spectral_radius(self) -> float:
        k = self.loop_states()
        return float(np.max(np.abs(np.linalg.eigvals(self.a[np.ix_(k, k)]))))

    def freqresp(self, omega: np.ndarray, ts_s: float, rows: list[int] | slice,
                 cols: list[int] | slice) -> np.ndarray:
        eye = np.eye(self.a.shape[0])
        b, c, d = self.b[:, cols], self.c[rows], self.d[rows][:, cols]
        out = [c @ np.linalg.solve(np.exp(1j * w * ts_s) * eye - self.a, b) + d for w in omega]
        return np.array(out)


def close(lin: ChainLin, lw: LiftedWing, flap_gain: float = 1.0, feedback: bool = True) -> Loop:
    """The closed loop. `flap_gain` scales every flap command at the plant input (common gain
    margin); `feedback=False` breaks the loop at the flap inputs (wing driven by d_flap only,
    flap commands still computed): the open loop seen at the plant input."""
    nw = lw.a.shape[0]
    nc = lin.a.shape[0]
    raw_b = lin.b[:, RAW] * lin.daq_gain[None, :]
    raw_d = lin.d[:4, RAW] * lin.daq_gain[None, :]
    stick_b, stick_d = lin.b[:, 0:1], lin.d[:4, 0:1]
    # flap command c = Cc x_c + Dc_raw m + Dc_stick stick
    c_x = np.hstack([raw_d @ lw.c_m, lin.c[:4]])
    a = np.zeros((nw + nc, nw + nc))
    a[:nw, :nw] = lw.a
    a[nw:, :nw] = raw_b @ lw.c_m
    a[nw:, nw:] = lin.a
    if feedback:
        a[:nw] += flap_gain * lw.b_v @ c_x
    b = np.zeros((nw + nc, 6))
    b[:nw, 0:4] = lw.b_v
    b[:nw, 4:5] = lw.b_g
    b[nw:, 5:6] = stick_b
    if feedback:
        b[:nw, 5:6] += flap_gain * lw.b_v @ stick_d
    c = np.zeros((9, nw + nc))
    d = np.zeros((9, 6))
    c[0:4] = c_x
    d[0:4, 5:6] = stick_d
    c[4, :nw] = lw.c_m[0]
    c[5:7, :nw] = lw.c_perf
    ip, iphi = lin.out("p_rad_s"), lin.out("phi_rad")
    c[7] = np.hstack([lin.d[ip, RAW] * lin.daq_gain @ lw.c_m, lin.c[ip]])
    c[8] = np.hstack([lin.d[iphi, RAW] * lin.daq_gain @ lw.c_m, lin.c[iphi]])
    d[7, 5], d[8, 5] = lin.d[ip, 0], lin.d[iphi, 0]
    return Loop(a, b, c, d, nw)


def simulate(loop: Loop, w: np.ndarray) -> np.ndarray:
    """Response z (n, 9) to the input sequence w (n, 6) from rest."""
    x = np.zeros(loop.a.shape[0])
    z = np.zeros((len(w), loop.c.shape[0]))
    for k, wk in enumerate(w):
        z[k] = loop.c @ x + loop.d @ wk
        x = loop.a @ x + loop.b @ wk
    return z
