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

Steps 1 (quantisation), 3 (latch and angle) and 4 are the wing block
(codegen/blocks/wing.py): the generated library's wing when the wing is the one the
library was built for, else CasADi's own evaluation of the same definition for this wing.
The C virtual wind tunnel (target_c/vwt/) runs the very same generated step, so the live
processes in lockstep give this trace bit for bit (tests/test_vwt_c.py).
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import casadi as ca
import numpy as np

from sewt.codegen.block import Block
from sewt.codegen.blocks.wing import sample_time_s
from sewt.codegen.chain import build_definitions
from sewt.codegen.config import Config
from sewt.errors import UserError
from sewt.host.sil.scenarios import Scenario
from sewt.host.wing.model import WingModel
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
        self._x = ca.DM(np.array(self.block.initial_state(), dtype=float))

    def step(self, u: Sequence[float] | np.ndarray) -> np.ndarray:
        # DM in, DM out: CasADi's evaluation without numpy round trips of the state
        x_next, y = self.block.function.call([self._x, ca.DM(np.asarray(u, dtype=float)),
                                              self._pdm])
        self._x = x_next
        return np.asarray(y, dtype=float).reshape(-1)

    def get_state(self) -> np.ndarray:
        return np.asarray(self._x, dtype=float).reshape(-1)

    @property
    def _pdm(self) -> ca.DM:
        return ca.DM(self._p) if self._p.size else ca.DM(0, 1)


def wing_instance(cfg: Config, wing: WingModel, model: SteppingBlock) -> SteppingBlock:
    """The wing block for `wing`: the library's (C) when `model` comes from a library built
    for this very wing, else CasADi's evaluation of the definition built for it."""
    from sewt.codegen.blocks import wing as wing_block
    from sewt.codegen.library import BlockInstance

    if isinstance(model, BlockInstance):
        lib_wing = model._lib.defs.blocks.get("wing")
        if lib_wing is not None and lib_wing.meta.get("wing_sha256") == wing.digest():
            return model._lib.instance("wing")
    return CasadiInstance(wing_block.build(cfg, wing))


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
    plant = wing_instance(cfg, wing, model)
    plant.reset()
    daq, pwm = _Daq(cfg), _Pwm(cfg)
    outputs: list[str] = list(model.outputs)
    y_all = np.zeros((n, len(outputs)))
    t = np.arange(n) * ts
    stick = np.array([sc.stick(x) for x in t])
    ctrl = np.array([sc.ctrl_enable(x) for x in t])
    gla = np.array([sc.gla_enable(x) for x in t])
    gust_sub = np.array([[sc.gust(sample_time_s(k, j, ts, substeps)) for j in range(substeps)]
                         for k in range(n)])
    applied = np.zeros((n, 4))
    m_wr = np.zeros((n, 2))
    samples = np.tile(daq.counts(np.zeros(5)), (substeps, 1))
    pending = np.asarray(pwm_map.step(np.zeros(4)))
    held = pwm.angle(pending)  # the servo holds neutral until the first edge
    bias = np.asarray(sc.sensor_bias, dtype=float)
    u = np.zeros(8)
    u_all = np.zeros((n, 8)) if record else None
    x_all = np.zeros((n, len(model.get_state()))) if record else None  # type: ignore[attr-defined]
    w_in = np.zeros(len(plant.inputs))
    w_in[6:11] = bias
    for k in range(n):
        u[0], u[1], u[2] = stick[k], ctrl[k], gla[k]
        u[3:] = samples.mean(axis=0)
        y = model.step(u)
        y_all[k] = y
        if u_all is not None and x_all is not None:
            u_all[k] = u
            x_all[k] = model.get_state()  # type: ignore[attr-defined]
        pending = np.asarray(pwm_map.step(y[:4]))
        applied[k] = held
        w_in[:4] = pending
        for j in range(substeps):
            w_in[4] = gust_sub[k, j]
            w_in[5] = sample_time_s(k, j, ts, substeps)
            out = np.asarray(plant.step(w_in))
            samples[j] = out[0:5]
        held = out[12:16]
        m_wr[k] = out[10], out[11]
    return Trace(t, stick, ctrl, gla, gust_sub[:, 0],
                 {name: y_all[:, i] for i, name in enumerate(outputs)}, applied,
                 m_wr[:, 0], m_wr[:, 1], u_all, x_all)
