"""The SIL loop: 1 kHz controller + roll simulation (generated C library), wing at 3 kHz.

Per 1 ms step k (time t_k):
  1. the DAQ delivered three samples (3000 Hz; ts·3000 in general) since step k−1:
     each is quantised to raw counts through the [daq] scale/offset (round, clamp to
     raw_min..raw_max); the model gets their mean (counts, as a double);
  2. the model step (controller + outer loop + roll simulation) gives four flap commands;
  3. pwm_map turns them into pulse widths [ns]; the PWM latches the newest pulse at each
     560 Hz period edge (edges resolved on the plant's 3 kHz grid), and the wing sees
     the angle of the latched pulse, (pulse − neutral) / (direction · gain);
  4. the wing advances three 1/3 ms steps (its own actuator lag and delay inside).
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from sewt.codegen.block import Block
from sewt.codegen.chain import build_definitions
from sewt.codegen.config import Config
from sewt.errors import UserError
from sewt.host.sil.scenarios import Scenario
from sewt.host.wing.model import WingModel
from sewt.host.wing.plant import WingPlant
from sewt.paths import DEFAULT_BUILD

DAQ_HZ = 3000
CHANNELS = ["balance_mx", "acc1", "acc2", "acc3", "acc4"]


class SteppingBlock(Protocol):
    """What the SIL needs of a generated block instance (codegen.library.BlockInstance)."""

    inputs: list[str]
    outputs: list[str]

    def step(self, u: Sequence[float] | np.ndarray) -> np.ndarray: ...

    def reset(self) -> None: ...


Instances = tuple[SteppingBlock, SteppingBlock]  # (model, pwm_map)


@dataclass
class Trace:
    """Every signal at 1 kHz, SI."""

    t_s: np.ndarray
    stick_rad_s: np.ndarray
    ctrl_enable: np.ndarray
    gla_enable: np.ndarray
    gust_m_s: np.ndarray
    model_out: dict[str, np.ndarray]
    flap_applied_rad: np.ndarray  # angle the wing saw at the step (PWM-quantised), (n, 4)
    m_wr_x_nm: np.ndarray
    m_wr_y_nm: np.ndarray
    # with `record`: the model's inputs as it saw them and its state after each step
    model_in: np.ndarray | None = None     # (n, inputs)
    model_state: np.ndarray | None = None  # (n, states)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.model_out[name]


class _Daq:
    def __init__(self, cfg: Config) -> None:
        ch = [getattr(cfg.daq, c) for c in CHANNELS]
        self.scale = np.array([c.scale for c in ch])
        self.offset = np.array([c.offset for c in ch])
        self.lo = np.array([c.raw_min for c in ch], dtype=float)
        self.hi = np.array([c.raw_max for c in ch], dtype=float)

    def counts(self, value: np.ndarray) -> np.ndarray:
        return np.clip(np.floor((value - self.offset) / self.scale + 0.5), self.lo, self.hi)


class _Pwm:
    def __init__(self, cfg: Config) -> None:
        w = cfg.pwm
        self.period_s = 1.0 / w.frequency_hz
        self.neutral = np.array(w.neutral_ns)
        self.gain = np.array(w.direction) * np.array(w.gain_ns_per_rad)

    def angle(self, pulse_ns: np.ndarray) -> np.ndarray:
        return (pulse_ns - self.neutral) / self.gain


def library_instances(cfg: Config, build_root: Path | None = None) -> Instances:
    """The model and pwm_map from the generated library, built in a folder of its own per
    configuration (build/sil/<hash>), so runs of different configurations never swap a
    library under each other."""
    from sewt.codegen.library import ModelLibrary
    from sewt.codegen.pipeline import Layout

    key = hashlib.sha256(cfg.model_dump_json().encode()).hexdigest()[:12]
    root = (build_root or DEFAULT_BUILD) / "sil" / key
    lib = ModelLibrary.ensure(cfg, Layout(root))
    return lib.instance("model"), lib.instance("pwm_map")


class CasadiInstance:
    """The same block evaluated by CasADi itself (no C): for cross-checks and machines
    without a compiler. Bit-identical to the library by construction (`sewt verify`)."""

    def __init__(self, block: Block) -> None:
        self.block = block
        self.inputs = [s.name for s in block.inputs]
        self.outputs = [s.name for s in block.outputs]
        self._p = np.array(block.param_values(), dtype=float)
        self.reset()

    def reset(self) -> None:
        self._x = np.array(self.block.initial_state(), dtype=float)

    def step(self, u: Sequence[float] | np.ndarray) -> np.ndarray:
        x_next, y = self.block.function(self._x, np.asarray(u, dtype=float), self._p)
        self._x = np.asarray(x_next, dtype=float).reshape(-1)
        return np.asarray(y, dtype=float).reshape(-1)

    def get_state(self) -> np.ndarray:
        return self._x.copy()


def casadi_instances(cfg: Config) -> Instances:
    defs = build_definitions(cfg)
    return CasadiInstance(defs.model), CasadiInstance(defs.blocks["pwm_map"])


def run(cfg: Config, wing: WingModel, sc: Scenario, instances: Instances | None = None,
        record: bool = False) -> Trace:
    """`record`: keep the model's inputs and its state after every step too (what
    `sewt replay` needs); the model instance then needs `get_state()`."""
    model, pwm_map = instances or library_instances(cfg)
    model.reset()
    ts = cfg.timing.ts_s
    n = round(sc.duration_s / ts)
    substeps = round(ts * DAQ_HZ)
    if substeps < 1 or abs(substeps - ts * DAQ_HZ) > 1e-9:
        raise UserError(f"timing.ts_s = {ts}: the SIL needs a whole number of {DAQ_HZ} Hz DAQ "
                        "samples per step")
    plant = WingPlant(wing, ts / substeps)
    daq, pwm = _Daq(cfg), _Pwm(cfg)
    outputs: list[str] = list(model.outputs)
    y_all = np.zeros((n, len(outputs)))
    t = np.arange(n) * ts
    stick = np.array([sc.stick(x) for x in t])
    ctrl = np.array([sc.ctrl_enable(x) for x in t])
    gla = np.array([sc.gla_enable(x) for x in t])
    gust_sub = np.array([[sc.gust(x + j * ts / substeps) for j in range(substeps)] for x in t])
    applied = np.zeros((n, 4))
    m_wr = np.zeros((n, 2))
    samples = np.tile(daq.counts(np.zeros(5)), (substeps, 1))
    pending = np.asarray(pwm_map.step(np.zeros(4)))
    latched = pending.copy()
    next_edge = 0.0
    bias = np.asarray(sc.sensor_bias, dtype=float)
    u = np.zeros(8)
    u_all = np.zeros((n, 8)) if record else None
    x_all = np.zeros((n, len(model.get_state()))) if record else None  # type: ignore[attr-defined]
    for k in range(n):
        u[0], u[1], u[2] = stick[k], ctrl[k], gla[k]
        u[3:] = samples.mean(axis=0)
        y = model.step(u)
        y_all[k] = y
        if u_all is not None and x_all is not None:
            u_all[k] = u
            x_all[k] = model.get_state()  # type: ignore[attr-defined]
        pending = np.asarray(pwm_map.step(y[:4]))
        applied[k] = pwm.angle(latched)
        for j in range(substeps):
            tj = t[k] + j * ts / substeps
            if tj + 1e-12 >= next_edge:
                latched = pending
                next_edge += pwm.period_s * math.floor((tj - next_edge) / pwm.period_s + 1.0)
            out = plant.step(pwm.angle(latched), gust_sub[k, j])
            samples[j] = daq.counts(out.measured() + bias)
        m_wr[k] = out.m_wr_x_nm, out.m_wr_y_nm
    return Trace(t, stick, ctrl, gla, gust_sub[:, 0],
                 {name: y_all[:, i] for i, name in enumerate(outputs)}, applied,
                 m_wr[:, 0], m_wr[:, 1], u_all, x_all)
