"""What `sewt-target` must compute, written again in Python, stage by stage, from the
configuration and the definitions — not from the generated C or the shared library:

    UDP datagrams ─► cannelloni decode ─► CAN decode (cantools) ─► DAQ step-mean
      (sum/count per message, held when none arrived) ─► model inputs (+ command port)
      ─► supervisor (nominal path) ─► model (CasADi's evaluation of the chained definition)
      ─► flap limits (angle and slew per channel, physical units from the configuration)
      ─► PWM map (the [pwm] numbers of the configuration) ─► PWM datagram (channel i = flap i)

`sewt verify --lockstep` feeds the real executable and this reference the same bytes and
compares every stage, every step, by IEEE-754 bit pattern (host/target_lockstep.py).
The supervisor is modelled on its fault-free path only (DISARMED → ARMED → ACTIVE and back):
a fault on the target shows as a mismatch of the `supervisor` stage.
"""

from __future__ import annotations

import hashlib
import math
import struct
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from sewt.codegen.chain import Definitions
from sewt.codegen.interfaces import CanDaq, build_interfaces

# the command port's words and the model inputs they set (the target holds the last value)
OPERATOR_INPUTS = {"stick": "stick_roll_rate_rad_s", "ctrl": "ctrl_enable", "gla": "gla_enable"}
CTRL_INPUT = "ctrl_enable"
PWM_MAGIC = 0x53505731  # 'SPW1'
_EFF, _RTR, _ERR, _FD_LEN = 0x80000000, 0x40000000, 0x20000000, 0x80


@dataclass(frozen=True)
class Frame:
    can_id: int
    extended: bool
    data: bytes


def decode_cannelloni(datagram: bytes) -> list[Frame]:
    """cannelloni v2 DATA: `version u8 | op u8 | seq u8 | count u16`, then per frame
    `can_id u32 | len u8 | data`, big-endian. Classic data frames only (a DAQ sends no
    other); a malformed datagram yields no frame at all."""
    if len(datagram) < 5:
        return []
    version, op, _seq, count = struct.unpack_from(">BBBH", datagram)
    if version != 2 or op != 0:
        return []
    frames, at = [], 5
    for _ in range(count):
        if at + 5 > len(datagram):
            return []
        raw_id, length = struct.unpack_from(">IB", datagram, at)
        at += 5
        if raw_id & (_RTR | _ERR) or length & _FD_LEN or at + length > len(datagram):
            return []
        frames.append(Frame(raw_id & 0x1FFFFFFF, bool(raw_id & _EFF), datagram[at:at + length]))
        at += length
    return frames


@dataclass
class DaqMean:
    """Per message: the raw counts summed (exact integers) and counted since the last step;
    each step every channel of a message that was heard becomes sum / count, as a double;
    a message not heard keeps its previous mean (0 before the first frame)."""

    daq: CanDaq
    sums: dict[str, int] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    means: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        from sewt.codegen.interfaces.dbc import to_cantools

        self._db = to_cantools(self.daq)
        self._by_id = {(m.frame_id, m.extended): m for m in self.daq.messages}
        for m in self.daq.messages:
            self.counts[m.name] = 0
            for s in m.signals:
                self.sums[s.channel] = 0
                self.means[s.channel] = 0.0

    def receive(self, frame: Frame) -> None:
        m = self._by_id.get((frame.can_id, frame.extended))
        if m is None or len(frame.data) != m.dlc:
            return  # another id, or another layout: not data
        raw = self._db.get_message_by_name(m.name).decode(frame.data, scaling=False)
        for s in m.signals:
            self.sums[s.channel] += int(raw[s.name])
        self.counts[m.name] += 1

    def step(self) -> dict[str, float]:
        for m in self.daq.messages:
            n = self.counts[m.name]
            if n > 0:
                for s in m.signals:
                    self.means[s.channel] = float(self.sums[s.channel]) / float(n)
            for s in m.signals:
                self.sums[s.channel] = 0
            self.counts[m.name] = 0
        return dict(self.means)


def physical_limits(defs: Definitions) -> dict[str, float]:
    """The C safety limits the configuration asks for, in SI units (rad, rad/s)."""
    c = defs.config.inner_loop
    return {
        "sewt_target_flap_limit_rad": c.flap_limit_deg * (math.pi / 180.0),
        "sewt_target_flap_rate_limit_rad_s": c.flap_rate_limit_deg_s * (math.pi / 180.0),
    }


@dataclass
class FlapLimits:
    """Last word on each flap: move at most `step` from the previous output toward the
    command (a NaN command holds), then saturate at ±limit."""

    limit_rad: float
    step_rad: float
    prev_rad: list[float] = field(default_factory=lambda: [0.0] * 4)

    def apply(self, cmd: Sequence[float]) -> list[float]:
        out = []
        for i, c in enumerate(cmd):
            prev = self.prev_rad[i]
            v = c
            if not abs(c - prev) <= self.step_rad:
                v = prev if math.isnan(c) else prev + math.copysign(self.step_rad, c - prev)
            v = min(max(v, -self.limit_rad), self.limit_rad)
            self.prev_rad[i] = v
            out.append(v)
        return out

    def neutral(self) -> list[float]:
        self.prev_rad = [0.0] * 4
        return [0.0] * 4


def pwm_pulses(defs: Definitions, flap_rad: Sequence[float]) -> list[int]:
    """pulse = clamp(floor(neutral + direction·gain·δ + 0.5), min, max) from [pwm], written to
    the servo as a whole number of nanoseconds."""
    w = defs.config.pwm
    out = []
    for i, d in enumerate(flap_rad):
        gain = float(w.direction[i]) * w.gain_ns_per_rad[i]
        v = math.floor(w.neutral_ns[i] + gain * d + 0.5)
        out.append(int(min(max(float(v), w.min_ns[i]), w.max_ns[i])))
    return out


def pwm_period_ns(defs: Definitions) -> int:
    return round(1e9 / defs.config.pwm.frequency_hz)


def decode_pwm_datagram(data: bytes) -> tuple[int, int, int, list[int]]:
    """As the virtual wind tunnel reads it: magic, step, period, then duty i for flap i+1."""
    if len(data) != 28:
        raise ValueError(f"PWM datagram must be 28 bytes, got {len(data)}")
    magic, step, period, *duty = struct.unpack(">7I", data)
    return magic, step, period, duty


def params_sha256(names: Sequence[str], values: Sequence[float]) -> str:
    """The target's parameter hash: sha256 of `name=<float.hex>` joined by ';'."""
    text = ";".join(f"{n}={float(v).hex()}" for n, v in zip(names, values, strict=True))
    return hashlib.sha256(text.encode()).hexdigest()


@dataclass
class StepInputs:
    """What the host did before one tick."""

    datagrams: list[bytes] = field(default_factory=list)
    operator: dict[str, float] = field(default_factory=dict)  # command word -> value sent
    params: dict[str, float] = field(default_factory=dict)  # committed at this step (XCP)
    arm: bool = False
    disarm: bool = False


@dataclass
class StepValues:
    """Every stage of one step, as the reference computes it (and as the target reports)."""

    inputs: list[float]  # model inputs as the model saw them (controller gate applied)
    state: str
    outputs: list[float]  # every model output
    flap_rad: list[float]  # after the C limits
    period_ns: int
    pulse_ns: list[int]  # the PWM datagram, channel i = flap i+1
    limited: bool = False  # the C limits changed a command this step


class TargetReference:
    """One sewt-target, step by step, from the definitions alone."""

    def __init__(self, defs: Definitions) -> None:
        self.defs = defs
        model = defs.model
        self.input_names = [s.name for s in model.inputs]
        self.output_names = [s.name for s in model.outputs]
        self.param_names = [p.name for p in model.params]
        self.flap_outputs = [self.output_names.index(f"flap{i}_cmd_rad") for i in range(1, 5)]
        daq = build_interfaces(defs.config).can
        self.daq_inputs = {s.channel: s.model_input for s in daq.signals()}
        self._daq = DaqMean(daq)
        lim = physical_limits(defs)
        self._limits = FlapLimits(lim["sewt_target_flap_limit_rad"],
                                  lim["sewt_target_flap_rate_limit_rad_s"]
                                  * defs.config.timing.ts_s)
        self.operator = {word: 0.0 for word in OPERATOR_INPUTS}
        self.state = "DISARMED"
        self.x = np.array(model.initial_state(), dtype=float)
        self.u = np.zeros(len(self.input_names))
        self.p = np.array(model.param_values(), dtype=float)
        self.y = np.zeros(len(self.output_names))
        self._x_next = np.zeros(len(self.x))
        # CasADi's own virtual machine, through its buffer interface (no per-call conversion)
        self._buf, self._eval = model.function.buffer()
        for i, arr in enumerate((self.x, self.u, self.p)):
            self._buf.set_arg(i, memoryview(arr))
        self._buf.set_res(0, memoryview(self._x_next))
        self._buf.set_res(1, memoryview(self.y))

    def params_with(self, writes: Mapping[str, float]) -> np.ndarray:
        p = self.p.copy()
        for name, value in writes.items():
            p[self.param_names.index(name)] = value
        return p

    def _model_inputs(self) -> None:
        self.u[:] = 0.0
        for channel, mean in self._daq.step().items():
            self.u[self.input_names.index(self.daq_inputs[channel])] = mean
        for word, name in OPERATOR_INPUTS.items():
            self.u[self.input_names.index(name)] = self.operator[word]

    def _supervise(self, inp: StepInputs, flaps_were_zero: bool) -> None:
        ctrl_on = self.u[self.input_names.index(CTRL_INPUT)] == 1.0
        if self.state == "DISARMED" and inp.arm:
            self.state = "ARMED"
        if self.state in ("ARMED", "ACTIVE") and inp.disarm:
            self.state = "DISARMED"
        elif self.state == "ARMED" and ctrl_on:
            self.state = "ACTIVE"
        elif self.state == "ACTIVE" and not ctrl_on and flaps_were_zero:
            self.state = "ARMED"

    def step(self, inp: StepInputs) -> StepValues:
        for datagram in inp.datagrams:
            for frame in decode_cannelloni(datagram):
                self._daq.receive(frame)
        self.operator.update(inp.operator)
        self._model_inputs()
        flaps_were_zero = all(self.y[i] == 0.0 for i in self.flap_outputs)
        self._supervise(inp, flaps_were_zero)
        if inp.params:
            self.p[:] = self.params_with(inp.params)
        if self.state not in ("ARMED", "ACTIVE"):
            self.u[self.input_names.index(CTRL_INPUT)] = 0.0  # the controller may not run
        self._eval()
        self.x[:] = self._x_next
        cmd = [float(self.y[i]) for i in self.flap_outputs]
        if self.state == "ACTIVE":
            flaps = self._limits.apply(cmd)
        else:
            flaps = self._limits.neutral()
        limited = any(struct.pack("<d", a) != struct.pack("<d", b)
                      for a, b in zip(flaps, cmd, strict=True)) and self.state == "ACTIVE"
        return StepValues(
            inputs=[float(v) for v in self.u], state=self.state,
            outputs=[float(v) for v in self.y], flap_rad=flaps,
            period_ns=pwm_period_ns(self.defs), pulse_ns=pwm_pulses(self.defs, flaps),
            limited=limited,
        )
