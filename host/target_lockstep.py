"""Drive the real `sewt-target` executable: start it, talk to its command port, feed DAQ
frames through python-can (`sewt-udp`), and run it in lockstep over scenario inputs.

`run_lockstep(build_dir, inputs)`: each row of raw model inputs becomes one DAQ frame per
message, the operator inputs go over the command port as exact hex floats, and one `tick`
runs one step; it returns the pulse widths of the tick replies (tests that compare with the
shared library). `sewt verify --lockstep` is the stronger check of host/target_proof.py.
"""

from __future__ import annotations

import select
import socket
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType

import can
import cantools
import numpy as np

from sewt.codegen.chain import MODEL_INPUTS
from sewt.codegen.config import Config
from sewt.codegen.interfaces import CanDaq, build_interfaces
from sewt.errors import UserError
from sewt.host.can_udp import UdpCanBus
from sewt.host.ports import free_udp_port

EXECUTABLE = "sewt-target"
READY_TIMEOUT_S = 60.0
_INPUT_NAMES = [s.name for s in MODEL_INPUTS]


def parse_reply(text: str) -> dict[str, str]:
    """`key=value key=value ...` → dict."""
    return dict(part.split("=", 1) for part in text.split() if "=" in part)


@dataclass
class StepResult:
    step: int
    state: str
    faults: int
    pulse_ns: list[int]
    flap_rad: list[float]
    inputs: list[float] = field(default_factory=list)  # the model's inputs as it used them
    outputs: list[float] = field(default_factory=list)  # every model output


def _hex_list(text: str) -> list[float]:
    return [float.fromhex(v) for v in text.split(",")] if text else []


def parse_step(text: str) -> StepResult:
    kv = parse_reply(text)
    if "step" not in kv:
        raise RuntimeError(f"sewt-target: unexpected reply {text!r}")
    return StepResult(
        step=int(kv["step"]), state=kv["state"], faults=int(kv["faults"], 16),
        pulse_ns=[int(v) for v in kv["pulse_ns"].split(",")],
        flap_rad=_hex_list(kv["flap_rad"]), inputs=_hex_list(kv.get("in", "")),
        outputs=_hex_list(kv.get("out", "")),
    )


@dataclass
class TargetProcess:
    """One running sewt-target with its ports; use as a context manager."""

    exe: Path
    pwm: str
    lockstep: bool = True
    extra_args: list[str] = field(default_factory=list)
    wrapper: list[str] = field(default_factory=list)  # e.g. ["qemu-aarch64"] for a cross build
    can_port: int = field(default_factory=free_udp_port)
    cmd_port: int = field(default_factory=free_udp_port)
    proc: subprocess.Popen[str] | None = None
    bus: UdpCanBus | None = None
    frames_sent: int = 0
    output: str = ""

    def __enter__(self) -> TargetProcess:
        self.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()

    def start(self) -> None:
        args = [
            *self.wrapper, str(self.exe), "--can", f"udp:127.0.0.1:{self.can_port}",
            "--pwm", self.pwm,
            "--cmd", f"127.0.0.1:{self.cmd_port}", *(["--lockstep"] if self.lockstep else []),
            *self.extra_args,
        ]
        self.proc = subprocess.Popen(
            args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
        )
        assert self.proc.stdout is not None
        # a target that hangs before its ready line must not hang the host (qemu: slow start)
        if not select.select([self.proc.stdout], [], [], READY_TIMEOUT_S)[0]:
            self.proc.kill()
            rest = self.proc.communicate()[0]
            raise RuntimeError(f"sewt-target printed no ready line in {READY_TIMEOUT_S:g} s: "
                               f"{rest}")
        line = self.proc.stdout.readline()
        if not line.startswith("sewt-target: ready"):  # "already in use" holds "ready" too
            rest = self.proc.communicate(timeout=5)[0]
            raise RuntimeError(f"sewt-target did not start: {line}{rest}")
        self.output = line
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.bind(("127.0.0.1", 0))
        self._sock.settimeout(5.0)
        self.bus = can.Bus(interface="sewt-udp", channel=f"127.0.0.1:{self.can_port}")

    def stop(self) -> str:
        """Ask it to quit (flaps neutral, statistics); return everything it printed."""
        if self.proc is None:
            return self.output
        if self.proc.poll() is None:
            try:
                self._sock.sendto(b"quit", ("127.0.0.1", self.cmd_port))
                self.output += self.proc.communicate(timeout=10)[0]
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.output += self.proc.communicate()[0]
        else:
            assert self.proc.stdout is not None
            self.output += self.proc.stdout.read()
        if self.bus is not None:
            self.bus.shutdown()
        self._sock.close()
        self.proc = None
        return self.output

    def command(self, text: str) -> None:
        self._sock.sendto(text.encode(), ("127.0.0.1", self.cmd_port))

    def ask(self, text: str) -> str:
        self.command(text)
        return self._sock.recv(4096).decode()

    def status(self) -> dict[str, str]:
        return parse_reply(self.ask("status"))

    def send_frames(self, messages: list[can.Message]) -> None:
        assert self.bus is not None
        self.bus.send_batch(messages)
        self.frames_sent += len(messages)

    def send_raw(self, datagram: bytes, frames: int = 0) -> None:
        """Arbitrary bytes to the CAN port; `frames`: how many of them the target will count."""
        assert self.bus is not None
        self.bus.send_raw(datagram)
        self.frames_sent += frames

    def tick(self) -> StepResult:
        """One lockstep step, after every frame sent so far has arrived."""
        return parse_step(self.ask(f"tick {self.frames_sent}"))

    def set_operator(self, stick_rad_s: float, ctrl: float, gla: float) -> None:
        self.command(f"stick {float(stick_rad_s).hex()}")
        self.command(f"ctrl {float(ctrl).hex()}")
        self.command(f"gla {float(gla).hex()}")


PWM_UDP_MAGIC = 0x53505731  # 'SPW1'


@dataclass(frozen=True)
class PwmDatagram:
    """One `--pwm udp:HOST:PORT` datagram: the four duty cycles of one step."""

    step: int
    period_ns: int
    duty_ns: tuple[int, int, int, int]


def parse_pwm_datagram(data: bytes) -> PwmDatagram:
    """Decode `magic u32 | step u32 | period_ns u32 | duty_ns u32 x 4`, big-endian."""
    import struct

    if len(data) != 28:
        raise ValueError(f"PWM datagram must be 28 bytes, got {len(data)}")
    magic, step, period, d1, d2, d3, d4 = struct.unpack(">7I", data)
    if magic != PWM_UDP_MAGIC:
        raise ValueError(f"not a sewt PWM datagram (magic 0x{magic:08x})")
    return PwmDatagram(step, period, (d1, d2, d3, d4))


def daq_frames(
    daq: CanDaq, raw: dict[str, int], db: cantools.database.Database | None = None
) -> list[can.Message]:
    """One frame per DAQ message carrying the raw counts given per channel, encoded by
    cantools from the exported definitions (`db`: pass `to_cantools(daq)` when looping)."""
    from sewt.codegen.interfaces.dbc import to_cantools

    db = db or to_cantools(daq)
    out = []
    for m in daq.messages:
        msg = db.get_message_by_name(m.name)
        values = {s.name: raw[s.channel] for s in m.signals}
        data = msg.encode(values, scaling=False, strict=False, padding=False)
        out.append(can.Message(arbitration_id=m.frame_id, data=data,
                               is_extended_id=m.extended))
    return out


def raw_row(row: np.ndarray, daq: CanDaq) -> dict[str, int]:
    """The DAQ channels of one input row as integers; CAN carries counts, nothing else."""
    out = {}
    for s in daq.signals():
        v = float(row[_INPUT_NAMES.index(s.model_input)])
        if not v.is_integer() or not s.raw_min <= v <= s.raw_max:
            raise UserError(f"lockstep input {s.model_input} = {v!r} is not an integer count "
                            f"in {s.raw_min}..{s.raw_max}: CAN carries raw counts only")
        out[s.channel] = int(v)
    return out


def run_lockstep(
    build_dir: Path,
    inputs: np.ndarray,
    cfg: Config | None = None,
    pwm_root: Path | None = None,
    wrapper: list[str] | None = None,
) -> np.ndarray:
    """Run `build_dir/sewt-target` in lockstep over `inputs` (n × 8 raw model inputs, in
    MODEL_INPUTS order); return the (n × 4) pulse widths in ns it wrote.

    The target is armed before the first step, so its supervisor passes the model's flap
    commands through from step 0 whenever the controller is enabled; any other state than
    ARMED/ACTIVE during the run is an error (it would not be the model's output).
    `wrapper` runs the executable through e.g. `qemu-aarch64` (a cross-built target).
    """
    import tempfile

    exe = Path(build_dir) / EXECUTABLE
    if not exe.is_file():
        raise UserError(f"{exe}: not built (run 'sewt build')")
    inputs = np.asarray(inputs, dtype=float)
    if inputs.ndim != 2 or inputs.shape[1] != len(_INPUT_NAMES):
        raise UserError(f"lockstep inputs must be (n, {len(_INPUT_NAMES)}), got {inputs.shape}")
    from sewt.codegen.interfaces.dbc import to_cantools

    daq = build_interfaces(cfg or Config()).can
    with tempfile.TemporaryDirectory(prefix="sewt-lockstep-") as tmp:
        root = pwm_root or Path(tmp)
        make_sysfs_tree(root)
        out = np.zeros((inputs.shape[0], 4))
        with TargetProcess(exe, f"sysfs:{root}", lockstep=True, wrapper=list(wrapper or [])) as t:
            idx = {name: i for i, name in enumerate(_INPUT_NAMES)}
            db = to_cantools(daq)
            sent: dict[str, float] = {}
            for k, row in enumerate(inputs):
                for word, name in (("stick", "stick_roll_rate_rad_s"), ("ctrl", "ctrl_enable"),
                                   ("gla", "gla_enable")):
                    value = float(row[idx[name]])
                    if word not in sent or sent[word].hex() != value.hex():
                        t.command(f"{word} {value.hex()}")  # the target holds the last value
                        sent[word] = value
                t.send_frames(daq_frames(daq, raw_row(row, daq), db))
                if k == 0:
                    t.command("arm")
                r = t.tick()
                if r.state not in ("ARMED", "ACTIVE"):
                    st = t.status()
                    raise UserError(f"sewt-target left ARMED/ACTIVE at step {k}: state {r.state}, "
                                    f"faults {st.get('faults')}, reject {st.get('reject')}")
                out[k] = r.pulse_ns
    return out


def make_sysfs_tree(root: Path, chip: int = 0, channels: int = 4) -> Path:
    """A stand-in for /sys/class/pwm: pwmchipN/{export,npwm} and pwmM/{period,duty_cycle,enable}."""
    d = root / f"pwmchip{chip}"
    d.mkdir(parents=True, exist_ok=True)
    (d / "export").write_text("")
    (d / "npwm").write_text(f"{channels}\n")
    for i in range(channels):
        ch = d / f"pwm{i}"
        ch.mkdir(exist_ok=True)
        for name in ("period", "duty_cycle", "enable"):
            (ch / name).write_text("0\n")
    return root


def read_pulses(root: Path, chip: int = 0) -> list[int]:
    return [int((root / f"pwmchip{chip}" / f"pwm{i}" / "duty_cycle").read_text())
            for i in range(4)]


def wait_for(predicate: Callable[[], bool], timeout_s: float = 5.0, poll_s: float = 0.01) -> bool:
    """Poll a callable until it returns true (free-run tests); no timing is asserted."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(poll_s)
    return bool(predicate())
