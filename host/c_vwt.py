"""The C virtual wind tunnel (`sewt-vwt`, target_c/vwt/): build it, run it, and drive it in
lockstep with `sewt-target` from one tick source.

Lockstep co-simulation (`cosim`): per 1 ms step k the driver
  1. sends the operator inputs to the target (exact hex floats, only when they change),
  2. ticks the target once the frames the tunnel sent so far are in (`tick FRAMES`): its
     model steps on the mean of the three DAQ samples of step k−1 and writes its UDP PWM
     datagram to the tunnel,
  3. ticks the tunnel (`tick k g0,g1,g2`, the scenario's gust at the three sample times as
     exact hex floats): it takes the newest pulse widths and runs the three samples of the
     generated wing, each one's DAQ frames to the target.
Before step 0 the tunnel's `prime` sends the frames of the wing at rest, which is what the
SIL feeds the model before the first sample. The SIL (host/sil/runner.py) runs the same
generated wing and the same model, so the two traces agree bit for bit (tests/test_vwt_c.py).
"""

from __future__ import annotations

import hashlib
import select
import socket
import subprocess
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType

import numpy as np

from sewt.codegen.config import Config
from sewt.host.target_lockstep import (
    READY_TIMEOUT_S,
    StepResult,
    TargetProcess,
    free_udp_port,
    parse_reply,
    parse_step,
)
from sewt.paths import DEFAULT_BUILD

EXECUTABLE = "sewt-vwt"
WING_OUTPUTS = 16  # codegen/blocks/wing.py OUTPUTS


def ensure_vwt(cfg: Config, build_root: Path | None = None, cc: str | None = None) -> Path:
    """`sewt-vwt` for `cfg`, generated and built in a folder of its own per configuration
    (build/vwt/<hash>) if missing or stale."""
    from sewt.codegen.build import default_cc
    from sewt.codegen.build_vwt import build_vwt
    from sewt.codegen.chain import build_definitions
    from sewt.codegen.interfaces import build_interfaces
    from sewt.codegen.pipeline import Layout, ensure_generated

    build_interfaces(cfg)  # a bad configuration (CAN layout) fails before any folder is made
    definitions = build_definitions(cfg)
    key = hashlib.sha256(cfg.model_dump_json().encode()).hexdigest()[:12]
    layout = Layout((build_root or DEFAULT_BUILD) / "vwt" / key)
    ensure_generated(definitions, layout.gen)
    return build_vwt(layout.gen, layout.root, cc or default_cc())


@dataclass
class VwtProcess:
    """One running sewt-vwt with ephemeral ports; use as a context manager."""

    exe: Path
    can_port: int
    lockstep: bool = False
    extra_args: list[str] = field(default_factory=list)
    pwm_port: int = field(default_factory=free_udp_port)
    control_port: int = field(default_factory=free_udp_port)
    proc: subprocess.Popen[str] | None = None
    ready: str = ""
    output: str = ""

    def __enter__(self) -> VwtProcess:
        self.start()
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.stop()

    def start(self) -> None:
        args = [str(self.exe), "--can", f"127.0.0.1:{self.can_port}", "--pwm-port",
                str(self.pwm_port), "--control-port", str(self.control_port),
                *(["--lockstep"] if self.lockstep else []), *self.extra_args]
        self.proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     text=True)
        assert self.proc.stdout is not None
        if not select.select([self.proc.stdout], [], [], READY_TIMEOUT_S)[0]:
            self.proc.kill()
            raise RuntimeError(f"sewt-vwt printed no ready line: {self.proc.communicate()[0]}")
        self.ready = self.proc.stdout.readline()
        if "vwt ready" not in self.ready:
            raise RuntimeError(f"sewt-vwt did not start: {self.ready}"
                               f"{self.proc.communicate(timeout=5)[0]}")
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.bind(("127.0.0.1", 0))
        self._sock.settimeout(5.0)

    def ask(self, text: str) -> str:
        self._sock.sendto(text.encode(), ("127.0.0.1", self.control_port))
        return self._sock.recv(8192).decode()

    def status(self) -> dict[str, str]:
        return parse_reply(self.ask("status"))

    def stop(self) -> str:
        if self.proc is None:
            return self.output
        if self.proc.poll() is None:
            self._sock.sendto(b"quit", ("127.0.0.1", self.control_port))
            try:
                self.output += self.proc.communicate(timeout=10)[0]
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.output += self.proc.communicate()[0]
        else:
            assert self.proc.stdout is not None
            self.output += self.proc.stdout.read()
        self._sock.close()
        self.proc = None
        return self.output


@dataclass
class VwtStep:
    step: int
    pulse_ns: list[float]  # the pulse widths the tunnel took for this step
    out: np.ndarray  # (3, 16): every wing output of the three samples
    frames: int


def parse_vwt_step(text: str) -> VwtStep:
    kv = parse_reply(text)
    if "step" not in kv:
        raise RuntimeError(f"sewt-vwt: unexpected reply {text!r}")
    values = [float.fromhex(v) for v in kv["out"].split(",")]
    return VwtStep(int(kv["step"]), [float(v) for v in kv["pulse_ns"].split(",")],
                   np.array(values).reshape(-1, WING_OUTPUTS), int(kv["frames"]))


@dataclass
class CosimTrace:
    target: list[StepResult]
    tunnel: list[VwtStep]


def cosim(target_exe: Path, vwt_exe: Path, sc: object, ts_s: float) -> CosimTrace:
    """Run `sc` (a host.sil.scenarios.Scenario) through the real sewt-target and sewt-vwt,
    both in lockstep, ticked from here; every step's replies."""
    from sewt.codegen.blocks.wing import sample_time_s
    from sewt.host.sil.scenarios import Scenario

    assert isinstance(sc, Scenario)
    n = round(sc.duration_s / ts_s)
    per = round(ts_s * 3000)
    trace = CosimTrace([], [])
    pwm_port = free_udp_port()
    with TargetProcess(target_exe, f"udp:127.0.0.1:{pwm_port}", lockstep=True) as t, \
            VwtProcess(vwt_exe, t.can_port, lockstep=True, pwm_port=pwm_port) as v:
        if any(sc.sensor_bias):
            v.ask("bias " + ",".join(float(b).hex() for b in sc.sensor_bias))
        frames = int(parse_reply(v.ask("prime"))["frames"])
        sent: dict[str, str] = {}
        for k in range(n):
            tk = k * ts_s
            for word, value in (("stick", sc.stick(tk)), ("ctrl", sc.ctrl_enable(tk)),
                                ("gla", sc.gla_enable(tk))):
                text = float(value).hex()
                if sent.get(word) != text:
                    t.command(f"{word} {text}")
                    sent[word] = text
            if k == 0:
                t.command("arm")
            trace.target.append(parse_step(t.ask(f"tick {frames}")))
            gusts = ",".join(float(sc.gust(sample_time_s(k, j, ts_s, per))).hex()
                             for j in range(per))
            step = parse_vwt_step(v.ask(f"tick {k} {gusts}"))
            trace.tunnel.append(step)
            frames = step.frames
    return trace
