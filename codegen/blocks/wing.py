"""The stand-in wing as the tunnel presents it to the target, one 3 kHz DAQ sample per step.

    PWM latch:  at each 560 Hz period edge the servo takes the newest pulse width
    angle       δ = (pulse − neutral) / (direction · gain)
    delay       the wing sees δ from `delay_samples` samples earlier (a FIFO in the state)
    wing        x⁺ = A_d x + B_d [δ_delayed; w_G],  y = C_d x⁺ + D_d [δ_delayed; w_G]
                (Eq. 7, exact zero-order hold at 1/3000 s; the servo lag is in A, B)
    DAQ         counts = clamp(floor((y_meas + bias − offset) / scale + 0.5), raw_min, raw_max)

This one definition is the wing of the SIL (host/sil/runner.py, through the generated
library or CasADi's own evaluation of it) and of the C virtual wind tunnel (target_c/vwt/),
so the live loop in lockstep is the SIL bit for bit. The time `t_s` of the sample is an
input: the caller forms it as k·Ts + (j·Ts)/3 (step k, sample j), the same double in Python
and C. The matrices are constants of the definition: a wing of its own is a block of its own.
"""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np

from sewt.codegen.block import Block, Signal, Symbols, clamp, make_function
from sewt.codegen.config import Config

DAQ_HZ = 3000
DT_S = 1.0 / DAQ_HZ
CHANNELS = ["balance_mx", "acc1", "acc2", "acc3", "acc4"]
# an edge within 1e-12 s of the sample counts as reached (as the SIL has always done)
EDGE_EPS_S = 1e-12

INPUTS = [
    *[Signal(f"flap{i}_pulse_ns", "ns", f"newest pulse width from the target, flap {i}")
      for i in range(1, 5)],
    Signal("gust_m_s", "m/s", "vertical gust velocity, positive up"),
    Signal("t_s", "s", "time of this sample: k*Ts + (j*Ts)/3"),
    Signal("bias_mx_nm", "N*m", "added to the measured balance moment (sensor offset)"),
    *[Signal(f"bias_acc{i}_m_s2", "m/s^2", f"added to accelerometer {i}") for i in range(1, 5)],
]
OUTPUTS = [
    Signal("balance_mx_raw", "counts", "DAQ count of M_x,WT"),
    *[Signal(f"acc{i}_raw", "counts", f"DAQ count of accelerometer {i}") for i in range(1, 5)],
    Signal("mx_wt_nm", "N*m", "balance roll moment M_x,WT (before the DAQ)"),
    *[Signal(f"acc{i}_m_s2", "m/s^2", f"accelerometer {i}, positive up") for i in range(1, 5)],
    Signal("m_wr_x_nm", "N*m", "wing-root bending moment"),
    Signal("m_wr_y_nm", "N*m", "wing-root torsion moment"),
    *[Signal(f"flap{i}_applied_rad", "rad", f"flap {i} angle the servo was given this sample")
      for i in range(1, 5)],
]


def _state_signals(n: int, names: list[str], delay: int, neutral: list[float]) -> list[Signal]:
    states = [Signal(f"wing_x{i}", "1", names[i] if i < len(names) else "") for i in range(n)]
    states += [Signal(f"fifo{j}_flap{i}_rad", "rad", f"flap {i} angle, {delay - j} samples old")
               for j in range(delay) for i in range(1, 5)]
    states += [Signal(f"flap{i}_latched_ns", "ns", f"pulse width the servo holds, flap {i}",
                      neutral[i - 1]) for i in range(1, 5)]
    states += [Signal("next_edge_s", "s", "time of the next PWM period edge")]
    return states


def build(cfg: Config, wing: object | None = None) -> Block:
    """The wing block for `wing` (a sewt.host.wing.WingModel; default: the shipped wing)."""
    from sewt.host.wing import WingModel, load_wing

    model: WingModel = wing if isinstance(wing, WingModel) else load_wing()
    ad, bd, cd, dd = model.discretize(DT_S)
    n = model.n_states
    delay = round(model.delay_s / DT_S)
    w = cfg.pwm
    period_s = 1.0 / w.frequency_hz
    gain = np.array(w.direction) * np.array(w.gain_ns_per_rad)  # the SIL's product
    states = _state_signals(n, list(model.states), delay, list(w.neutral_ns))
    x, u = Symbols(states, "x"), Symbols(INPUTS, "u")
    p = Symbols([], "p")

    t, edge = u["t_s"], x["next_edge_s"]
    latch = t + EDGE_EPS_S >= edge
    latched = [ca.if_else(latch, u[f"flap{i}_pulse_ns"], x[f"flap{i}_latched_ns"])
               for i in range(1, 5)]
    edge_next = ca.if_else(latch, edge + period_s * ca.floor((t - edge) / period_s + 1.0), edge)
    angle = [(latched[i] - w.neutral_ns[i]) / float(gain[i]) for i in range(4)]

    fifo = [[x[f"fifo{j}_flap{i}_rad"] for i in range(1, 5)] for j in range(delay)]
    delayed = fifo[0] if delay else angle
    fifo_next = [*fifo[1:], angle] if delay else []

    xw = ca.vertcat(*[x[f"wing_x{i}"] for i in range(n)])
    uw = ca.vertcat(*delayed, u["gust_m_s"])
    xw_next = ca.mtimes(ca.DM(ad), xw) + ca.mtimes(ca.DM(bd), uw)
    y = ca.mtimes(ca.DM(cd), xw_next) + ca.mtimes(ca.DM(dd), uw)

    bias = [u["bias_mx_nm"], *[u[f"bias_acc{i}_m_s2"] for i in range(1, 5)]]
    counts = []
    for i, name in enumerate(CHANNELS):
        ch = getattr(cfg.daq, name)
        raw = ca.floor((y[i] + bias[i] - ch.offset) / ch.scale + 0.5)
        counts.append(clamp(raw, float(ch.raw_min), float(ch.raw_max)))

    x_all = [*[xw_next[i] for i in range(n)], *[v for row in fifo_next for v in row],
             *latched, edge_next]
    outs = [*counts, *[y[i] for i in range(7)], *angle]
    f = make_function("wing", x, u, p, x_all, outs)
    # the file's name only: generated text must not depend on where the checkout lives
    doc = (__doc__ or "") + (f"\nWing: {Path(model.source).name} ({n} states, delay {delay} "
                             f"samples, sha256 {model.digest()[:12]}).")
    blk = Block("wing", doc, INPUTS, OUTPUTS, states, [], f, "Eq. 7, §6")
    blk.meta["wing_sha256"] = model.digest()
    blk.meta["delay_samples"] = str(delay)
    return blk


def sample_time_s(step: int, sample: int, ts_s: float, per_step: int = 3) -> float:
    """The time of sample `sample` (0..per_step-1) of target step `step`, formed exactly as
    the SIL and the C vwt form it: step·Ts + (sample·Ts)/per_step."""
    return step * ts_s + sample * ts_s / per_step


def tunnel_profile(cfg: Config, steps: int, rng: np.random.Generator) -> np.ndarray:
    """Inputs as the tunnel sees them (for `sewt verify`): three samples per target step,
    pulse widths a target would send (whole ns, ±15°, held for a step), a harmonic gust,
    sample times as the SIL forms them, a small sensor bias now and then."""
    w, ts = cfg.pwm, cfg.timing.ts_s
    per = round(ts * DAQ_HZ)
    gain = np.array(w.direction) * np.array(w.gain_ns_per_rad)
    angle = np.repeat(rng.uniform(-0.26, 0.26, (steps // 50 + 1, 4)), 50, axis=0)[:steps]
    angle += rng.normal(0, 0.01, angle.shape)
    pulses = np.floor(np.array(w.neutral_ns) + gain * angle + 0.5)
    rows = []
    for k in range(steps):
        bias = rng.normal(0, 0.5, 5) if k % 997 < 100 else np.zeros(5)
        for j in range(per):
            t = sample_time_s(k, j, ts, per)
            gust = 0.5 * np.sin(2 * np.pi * 8.5 * t)
            rows.append([*pulses[k], gust, t, *bias])
    return np.array(rows)
