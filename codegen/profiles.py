"""Input profiles for verification: the paper's three scenarios and seeded random inputs.

The scenario profiles are recorded from a closed loop of the CasADi model with a small
surrogate wing (a quasi-static flap moment plus one 8.5 Hz bending mode driven by flaps and
gust), so the verified trajectories look like the paper's: Φ up to 60°, flaps moving, GLA
working. Once recorded, a profile is plain data fed identically to C and to CasADi.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sewt.codegen.block import Block
from sewt.codegen.chain import Definitions
from sewt.codegen.config import DEG

# Surrogate wing: dM_x/dδ per flap [N·m/rad], flaps up roll right (see placeholder design).
_FLAP_EFFECT_NM_RAD = np.array([-15.0, -18.0, -22.0, -25.0])
_BENDING_HZ, _BENDING_ZETA = 8.5, 0.02


@dataclass(frozen=True)
class Profile:
    name: str
    inputs: np.ndarray  # (n_steps, n_inputs) in the block's input order


def stick_profile(scenario: int, t: np.ndarray) -> np.ndarray:
    """Stick roll-rate command [rad/s] of the paper's scenarios (Figs. 11, 12; zero for 13)."""
    full = 15.0 * DEG
    if scenario == 1:  # full right stick, released at 14 s
        return np.where((t >= 1.0) & (t < 14.0), full, 0.0)
    if scenario == 2:  # alternating left-right, occasional return to zero, within ±35°
        pattern = [(1, 0.0), (2, full), (1, 0.0), (3, -full), (1, 0.0), (2, full),
                   (2, -full), (1, 0.0), (1.5, full), (1.5, -full), (1, full), (2, 0.0)]
        out, t0 = np.zeros_like(t), 0.0
        for dur, val in pattern:
            out[(t >= t0) & (t < t0 + dur)] = val
            t0 += dur
        return out
    if scenario == 3:
        return np.zeros_like(t)
    raise ValueError(f"scenario must be 1, 2 or 3, got {scenario}")


SCENARIO_SECONDS = {1: 30.0, 2: 20.0, 3: 15.0}
GUST_ON_S, CTRL_ON_S = 1.0, 6.0  # scenario 3: gust first, controller switched on part-way


def scenario_profile(defs: Definitions, scenario: int) -> Profile:
    """Closed loop of the CasADi chain with the surrogate wing; returns the model inputs."""
    model = defs.model
    ts = defs.config.timing.ts_s
    n = round(SCENARIO_SECONDS[scenario] / ts)
    t = np.arange(n) * ts
    stick = stick_profile(scenario, t)
    ctrl = np.ones(n) if scenario != 3 else (t >= CTRL_ON_S).astype(float)
    gust = np.zeros(n) if scenario != 3 else np.where(t >= GUST_ON_S, 1.0, 0.0)
    daq = defs.config.daq
    scales = np.array([daq.balance_mx.scale, daq.acc1.scale, daq.acc2.scale,
                       daq.acc3.scale, daq.acc4.scale])
    offsets = np.array([daq.balance_mx.offset, daq.acc1.offset, daq.acc2.offset,
                        daq.acc3.offset, daq.acc4.offset])
    # each channel within the counts the target accepts (raw range ∩ plausible values)
    from sewt.codegen.interfaces.can_daq import CHANNEL_NAMES, build_can_daq

    ranges = {s.channel: s.check_raw_range() for s in build_can_daq(defs.config).signals()}
    lo = np.array([ranges[ch][0] for ch in CHANNEL_NAMES])
    hi = np.array([ranges[ch][1] for ch in CHANNEL_NAMES])

    w = 2 * math.pi * _BENDING_HZ
    q = qd = 0.0  # bending mode: tip deflection [m] and its rate
    step = _Stepper(model)
    flaps = np.zeros(4)
    u_all = np.zeros((n, len(model.inputs)))
    for k in range(n):
        gust_n = 4.0 * gust[k] * math.sin(2 * math.pi * _BENDING_HZ * t[k])
        force = gust_n - 30.0 * (flaps[2] + flaps[3])  # outer flaps act on the mode
        qdd = force - 2 * _BENDING_ZETA * w * qd - w * w * q
        qd += ts * qdd
        q += ts * qd
        mx = float(_FLAP_EFFECT_NM_RAD @ flaps) - 2.0 * gust_n - 400.0 * q
        acc = np.array([0.8, 0.7, 1.0, 0.9]) * qdd
        phys = np.concatenate([[mx], acc])
        raw = np.clip(np.round((phys - offsets) / scales), lo, hi)
        u_all[k] = np.concatenate([[stick[k], ctrl[k], 1.0], raw])
        flaps = step(u_all[k])[:4]
    return Profile(f"scenario {scenario}", u_all)


class _Stepper:
    """CasADi's own evaluation of a block, one step at a time, through its low-overhead
    buffer interface (a plain call converts every argument and costs ~20x more)."""

    def __init__(self, block: Block) -> None:
        self.x = np.array(block.initial_state(), dtype=float)
        self.u = np.zeros(len(block.inputs))
        self.p = np.array(block.param_values(), dtype=float)
        self.x_next = np.zeros(len(block.states))
        self.y = np.zeros(len(block.outputs))
        self._buf, self._eval = block.function.buffer()
        for i, arr in enumerate((self.x, self.u, self.p)):
            self._buf.set_arg(i, memoryview(arr))
        self._buf.set_res(0, memoryview(self.x_next))
        self._buf.set_res(1, memoryview(self.y))

    def __call__(self, u: np.ndarray) -> np.ndarray:
        self.u[:] = u
        self._eval()
        self.x[:] = self.x_next
        return self.y


def _dwell(rng: np.random.Generator, n: int, values: np.ndarray) -> np.ndarray:
    """Piecewise-constant sequence: random values held for random durations."""
    out = np.empty(n)
    k = 0
    while k < n:
        d = int(rng.integers(1, 2000))
        out[k : k + d] = rng.choice(values)
        k += d
    return out


def random_model_profile(defs: Definitions, n: int, rng: np.random.Generator) -> Profile:
    """Stick beyond its limit, switches toggling (and near their threshold), raw DAQ counts
    over and beyond the full range: every saturation and mode of the chain is exercised."""
    lim = defs.config.pilot.stick_rate_limit_deg_s * DEG
    stick = _dwell(rng, n, np.linspace(-2 * lim, 2 * lim, 41)) + rng.normal(0, 0.1 * lim, n)
    spikes = rng.random(n) < 0.001
    stick[spikes] = rng.choice([-10.0, 10.0], spikes.sum())
    ctrl = _dwell(rng, n, np.array([0.0, 1.0, 1.0, 1.0, 0.4999, 0.5001]))
    gla = _dwell(rng, n, np.array([0.0, 1.0, 1.0]))
    raw_span = defs.config.daq.balance_mx.raw_max
    raws = []
    for _ in range(5):
        walk = np.cumsum(rng.normal(0, 30, n))
        walk = np.clip(walk, -1.2 * raw_span, 1.2 * raw_span)
        raws.append(np.round(walk + _dwell(rng, n, np.array([0.0, 0.0, 500.0, -2000.0]))))
    return Profile("random", np.column_stack([stick, ctrl, gla, *raws]))


def random_block_profile(block: Block, n: int, rng: np.random.Generator) -> Profile:
    """Random inputs of a block alone, wide enough to drive every clamp it has."""
    cols = []
    for s in block.inputs:
        scale = _typical_magnitude(s.unit)
        col = _dwell(rng, n, rng.normal(0, 2 * scale, 64)) + rng.normal(0, 0.2 * scale, n)
        cols.append(col)
    return Profile("random", np.column_stack(cols))


def _typical_magnitude(unit: str) -> float:
    return {
        "rad": 1.0,
        "rad/s": 0.5,
        "rad/s^2": 1.0,
        "N*m": 50.0,
        "m/s^2": 30.0,
        "counts": 20000.0,
        "1": 1.0,
    }.get(unit, 1.0)


def perturbed_params(block: Block, rng: np.random.Generator) -> np.ndarray:
    """Defaults scaled by U(0.5, 1.5), kept inside each parameter's bounds."""
    p = np.array(block.param_values(), dtype=float)
    lo = np.array([q.lo for q in block.params])
    hi = np.array([q.hi for q in block.params])
    return np.clip(p * rng.uniform(0.5, 1.5, p.shape), lo, hi)
