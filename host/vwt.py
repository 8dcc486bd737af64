"""`sewt vwt --engine python`: the virtual wind tunnel — the stand-in wing as a Python process.

The default engine is the C tunnel `sewt-vwt` (target_c/vwt/, host/c_vwt.py): the generated
wing block, the same wire formats and control port, real-time at 3 kHz. This one takes any
`--wing`, and runs the numpy plant (WingPlant), not the generated block.

It plays the tunnel for end-to-end runs without one: the wing plant runs at 3 kHz, each
sample goes out as the DAQ's CAN frames over the UDP CAN transport (`sewt-udp`, the
cannelloni wire format the target reads), and the flaps follow the pulse widths the target
sends over UDP PWM. A harmonic gust generator can be switched on and off while it runs.

Wall-clock pacing: each 1/3000 s sample has an absolute deadline. A late sample is sent at
once and counted; samples up to one target step (1 ms) behind are caught up, so the wing's
time stays the wall-clock time; beyond that they are skipped and counted, never burst.

PWM failsafe, like a servo controller's: more than `pwm_failsafe_ms` (default 20 ms)
without a PWM datagram and the flaps go to neutral (counted, with the silence measured),
until the next datagram arrives. A dead target cannot hold the flaps deflected.

Control port (UDP, text): `gust on`, `gust off`, `gust hz X`, `gust amp X` (m/s),
`bias h,h,h,h,h` (added to what the five sensors measure, as the C tunnel), `status`,
`quit`. Every command is answered with the status line.
"""

from __future__ import annotations

import math
import select
import socket
import struct
import time
from dataclasses import dataclass, field

import can
import numpy as np

from sewt.codegen.config import Config
from sewt.codegen.interfaces import CanDaq, build_interfaces
from sewt.codegen.interfaces.dbc import to_cantools
from sewt.errors import UserError
from sewt.host.wing import WingModel, WingPlant

_PWM = struct.Struct(">IIIIIII")
DAQ_RATE_HZ = 3000.0
PWM_FAILSAFE_MS = 20.0


@dataclass
class Gust:
    """Harmonic gust w_G = amplitude · sin(2π f t), switched on and off at run time."""

    frequency_hz: float = 8.5
    amplitude_m_s: float = 0.5
    on: bool = False
    t_on_s: float = 0.0  # `gust on` starts the harmonic at phase zero (as the C tunnel)

    def value(self, t_s: float) -> float:
        if not self.on:
            return 0.0
        return self.amplitude_m_s * math.sin(2.0 * math.pi * self.frequency_hz
                                             * (t_s - self.t_on_s))


@dataclass
class Counters:
    samples: int = 0
    late: int = 0
    skipped: int = 0
    frames_sent: int = 0
    pwm_received: int = 0
    pwm_rejected: int = 0
    last_pwm_step: int = -1
    failsafe: int = 0  # times the PWM went silent and the flaps were put to neutral
    failsafe_silence_ms: float = 0.0  # the silence measured at the last one

    def line(self, gust: Gust, flaps_rad: np.ndarray) -> str:
        deg = ",".join(f"{math.degrees(v):.3f}" for v in flaps_rad)
        return (f"samples={self.samples} late={self.late} skipped={self.skipped} "
                f"frames={self.frames_sent} pwm={self.pwm_received} "
                f"pwm_rejected={self.pwm_rejected} failsafe={self.failsafe} "
                f"failsafe_silence_ms={self.failsafe_silence_ms:.1f} "
                f"gust={'on' if gust.on else 'off'} "
                f"gust_hz={gust.frequency_hz:g} gust_amp_m_s={gust.amplitude_m_s:g} "
                f"flaps_deg={deg}")


class DaqEncoder:
    """Measured values (SI) → raw counts → one CAN frame per DAQ message (cantools packs)."""

    def __init__(self, daq: CanDaq, cfg: Config) -> None:
        self._db = to_cantools(daq)
        self._messages = [(m, self._db.get_message_by_name(m.name)) for m in daq.messages]
        self._scale = {ch: getattr(cfg.daq, ch) for ch in
                       ("balance_mx", "acc1", "acc2", "acc3", "acc4")}

    def raw(self, measured: np.ndarray) -> dict[str, int]:
        out = {}
        for value, (ch, c) in zip(measured, self._scale.items(), strict=True):
            counts = round((float(value) - c.offset) / c.scale)
            out[ch] = int(min(max(counts, c.raw_min), c.raw_max))
        return out

    def frames(self, measured: np.ndarray) -> list[can.Message]:
        raw = self.raw(measured)
        return [
            can.Message(arbitration_id=m.frame_id, is_extended_id=m.extended,
                        data=msg.encode({s.name: raw[s.channel] for s in m.signals},
                                        scaling=False, strict=False, padding=False))
            for m, msg in self._messages
        ]


@dataclass
class PwmDecoder:
    """Pulse widths from the target's UDP PWM datagrams → flap angles (inverse PWM map)."""

    cfg: Config
    flaps_rad: np.ndarray = field(default_factory=lambda: np.zeros(4))
    failsafe_s: float = PWM_FAILSAFE_MS / 1e3
    last_rx_s: float | None = None  # time.monotonic() of the last datagram
    neutral_held: bool = False

    def angle(self, duty_ns: tuple[int, ...]) -> np.ndarray:
        p = self.cfg.pwm
        return np.array([
            (duty_ns[i] - p.neutral_ns[i]) / (p.direction[i] * p.gain_ns_per_rad[i])
            for i in range(4)
        ])

    def feed(self, datagram: bytes, counters: Counters) -> None:
        if len(datagram) != _PWM.size:
            counters.pwm_rejected += 1
            return
        _magic, step, _period, *duty = _PWM.unpack(datagram)
        counters.pwm_received += 1
        counters.last_pwm_step = step
        self.flaps_rad = self.angle(tuple(duty))
        self.last_rx_s = time.monotonic()
        self.neutral_held = False

    def check_silence(self, now_s: float, counters: Counters) -> None:
        """The servo controller's failsafe: silent longer than `failsafe_s` → neutral."""
        if self.last_rx_s is None or self.neutral_held or now_s - self.last_rx_s <= self.failsafe_s:
            return
        self.flaps_rad = np.zeros(4)
        self.neutral_held = True
        counters.failsafe += 1
        counters.failsafe_silence_ms = 1e3 * (now_s - self.last_rx_s)


class VirtualWindTunnel:
    def __init__(
        self,
        wing: WingModel,
        cfg: Config,
        can_channel: str,
        pwm_port: int,
        control_port: int = 0,
        gust: Gust | None = None,
        pwm_failsafe_ms: float = PWM_FAILSAFE_MS,
    ) -> None:
        self.plant = WingPlant(wing, dt_s=1.0 / DAQ_RATE_HZ)
        self.cfg = cfg
        self.gust = gust or Gust()
        self.bias = np.zeros(5)  # N·m, m/s²: added to [M_x,WT, acc1..4] (`bias` command)
        self.counters = Counters()
        self.encoder = DaqEncoder(build_interfaces(cfg).can, cfg)
        self.pwm = PwmDecoder(cfg, failsafe_s=pwm_failsafe_ms / 1e3)
        self.bus = can.Bus(interface="sewt-udp", channel=can_channel)
        self._pwm_sock = self._bind(pwm_port, "PWM")
        self._ctl_sock = self._bind(control_port, "control")
        self.running = True

    @staticmethod
    def _bind(port: int, what: str) -> socket.socket:
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            s.bind(("127.0.0.1", port))
        except OSError as exc:
            raise UserError(f"{what} port {port}: cannot bind ({exc.strerror})") from None
        s.setblocking(False)
        return s

    @property
    def control_port(self) -> int:
        return int(self._ctl_sock.getsockname()[1])

    @property
    def pwm_port(self) -> int:
        return int(self._pwm_sock.getsockname()[1])

    def status(self) -> str:
        return self.counters.line(self.gust, self.pwm.flaps_rad)

    def _drain(self) -> None:
        """Everything waiting on the PWM and control sockets, without blocking."""
        ready, _, _ = select.select([self._pwm_sock, self._ctl_sock], [], [], 0)
        if self._pwm_sock in ready:
            while True:
                try:
                    self.pwm.feed(self._pwm_sock.recv(64), self.counters)
                except BlockingIOError:
                    break
        self.pwm.check_silence(time.monotonic(), self.counters)
        if self._ctl_sock in ready:
            while True:
                try:
                    data, peer = self._ctl_sock.recvfrom(256)
                except BlockingIOError:
                    break
                reply = self.command(data.decode(errors="replace").strip())
                self._ctl_sock.sendto(reply.encode(), peer)

    def command(self, text: str) -> str:
        words = text.split()
        try:
            if words == ["gust", "on"]:
                if not self.gust.on:
                    self.gust.t_on_s = self.plant.t_s
                self.gust.on = True
            elif words == ["gust", "off"]:
                self.gust.on = False
            elif len(words) == 3 and words[:2] == ["gust", "hz"]:
                self.gust.frequency_hz = _positive(words[2])
            elif len(words) == 3 and words[:2] == ["gust", "amp"]:
                self.gust.amplitude_m_s = _positive(words[2], allow_zero=True)
            elif len(words) == 2 and words[0] == "bias":
                self.bias = _bias(words[1])
            elif words == ["quit"]:
                self.running = False
            elif words != ["status"]:
                return f"error: unknown command {text!r}"
        except ValueError as exc:
            return f"error: {exc}"
        return self.status()

    def sample(self) -> None:
        """One 1/3000 s sample: plant step with the latest flaps, DAQ frames out."""
        out = self.plant.step(self.pwm.flaps_rad, self.gust.value(self.plant.t_s))
        frames = self.encoder.frames(out.measured() + self.bias)
        self.bus.send_batch(frames)
        self.counters.frames_sent += len(frames)
        self.counters.samples += 1

    def run(self, duration_s: float | None = None) -> Counters:
        period = 1.0 / DAQ_RATE_HZ
        catch_up = 3 * period  # one 1 kHz target step
        start = time.perf_counter()
        next_t = start
        while self.running and (duration_s is None or next_t - start < duration_s):
            self._drain()
            now = time.perf_counter()
            if now - next_t > catch_up:
                missed = int((now - next_t) / period)
                self.counters.skipped += missed
                next_t += missed * period
            elif now > next_t + 0.2 * period:
                self.counters.late += 1
            self.sample()
            next_t += period
            _sleep_until(next_t)
        return self.counters

    def close(self) -> None:
        self.bus.shutdown()
        self._pwm_sock.close()
        self._ctl_sock.close()


def _sleep_until(deadline: float) -> None:
    """Coarse sleep, then a short spin: time.sleep alone overshoots by ~0.1 ms here."""
    remaining = deadline - time.perf_counter()
    if remaining > 1e-4:
        time.sleep(remaining - 8e-5)
    while time.perf_counter() < deadline:
        pass


def _positive(text: str, allow_zero: bool = False) -> float:
    value = float(text)
    if not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        raise ValueError(f"expected a {'non-negative' if allow_zero else 'positive'} number, "
                         f"got {text!r}")
    return value


def _bias(text: str) -> np.ndarray:
    """`bias h,h,h,h,h`: five finite numbers (decimal or C99 hex, as the C tunnel's strtod)."""
    try:
        values = [float.fromhex(x) if "0x" in x.lower() else float(x) for x in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 5 or not all(math.isfinite(v) for v in values):
        raise ValueError(f"bias takes 5 comma-separated numbers, got {text!r}")
    return np.asarray(values, dtype=float)
