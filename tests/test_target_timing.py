"""Supervision in time and the failsafe outside the process, on the real free-running
sewt-target: a freeze (`kill -STOP`) and a death (`kill -9`) while ACTIVE with the flaps
deflected.

Nothing here asserts how long the test took. The figures checked are the target's and the
watchdog's own measurements (the gap the target reports, the silence the watchdog reports)
and, for UDP PWM, the kernel's receive timestamps (SO_TIMESTAMPNS) of the datagrams: the
neutral one must follow the last live one by at most the watchdog time plus its 1 ms look
interval and a margin. The DAQ feeder is a Python thread, so the build gives the DAQ a
500 ms timeout (as in test_target_freerun.py). The target runs real-time (SCHED_FIFO, its
watchdog one priority above), as on a rig: at normal priority on this shared VM the
watchdog's own wake-ups are late by milliseconds.
"""

from __future__ import annotations

import os
import signal
import socket
import struct
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import can
import pytest
from slow_daq import slow_daq_config
from supervising_host import SupervisingHost

from sewt.codegen.build_target import build_target
from sewt.codegen.config import Config
from sewt.codegen.interfaces import CanDaq, build_interfaces
from sewt.codegen.pipeline import Layout, ensure_built
from sewt.host.target_lockstep import (
    TargetProcess,
    daq_frames,
    free_udp_port,
    make_sysfs_tree,
    parse_pwm_datagram,
    wait_for,
)

NEUTRAL = (760000,) * 4
STICK = 0.2617993877991494
WATCHDOG_MS = 20
LOOK_MS = 1  # the watchdog looks every millisecond
PERIOD_MS = 1  # and may see the last heartbeat up to one loop period late
MARGIN_MS = 4  # receive path and scheduling of the watchdog itself
SILENCE_MAX_US = (WATCHDOG_MS + LOOK_MS + PERIOD_MS) * 1000
SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)


@pytest.fixture(scope="module")
def slow_daq_cfg(tmp_path_factory: pytest.TempPathFactory) -> Config:
    return slow_daq_config(tmp_path_factory.mktemp("timing_daq"))


@pytest.fixture(scope="module")
def exe(slow_daq_cfg: Config, tmp_path_factory: pytest.TempPathFactory) -> Path:
    layout = Layout(tmp_path_factory.mktemp("timing"))
    ensure_built(slow_daq_cfg, layout)
    return build_target(layout.gen, layout.root, "cc")


@pytest.fixture(scope="module")
def daq(slow_daq_cfg: Config) -> CanDaq:
    return build_interfaces(slow_daq_cfg).can


class Feeder:
    """DAQ frames about every millisecond from a thread (in range, non-zero moment)."""

    def __init__(self, t: TargetProcess, daq: CanDaq) -> None:
        self.t = t
        self.frames = daq_frames(daq, {"balance_mx": 300, "acc1": 100, "acc2": 100,
                                       "acc3": 100, "acc4": 100})
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    def run(self) -> None:
        assert self.t.bus is not None
        while not self.stop.wait(0.001):
            try:
                self.t.bus.send_batch(self.frames)
            except (can.CanError, OSError):
                return

    def close(self) -> None:
        self.stop.set()
        self.thread.join()


@dataclass
class PwmSink:
    """The UDP PWM receiver: every datagram with its kernel receive time."""

    sock: socket.socket = field(default_factory=lambda: socket.socket(socket.AF_INET,
                                                                      socket.SOCK_DGRAM))
    seen: list[tuple[int, tuple[int, ...]]] = field(default_factory=list)
    stop: threading.Event = field(default_factory=threading.Event)

    def __post_init__(self) -> None:
        self.sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    @property
    def spec(self) -> str:
        return f"udp:127.0.0.1:{self.sock.getsockname()[1]}"

    def run(self) -> None:
        while not self.stop.is_set():
            try:
                data, anc, _, _ = self.sock.recvmsg(64, socket.CMSG_SPACE(16))
            except TimeoutError:
                continue
            except OSError:
                return
            ts_ns = 0
            for level, kind, raw in anc:
                if level == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS:
                    sec, nsec = struct.unpack("qq", raw[:16])
                    ts_ns = sec * 1_000_000_000 + nsec
            self.seen.append((ts_ns, parse_pwm_datagram(data).duty_ns))

    def close(self) -> None:
        self.stop.set()
        self.thread.join()
        self.sock.close()

    def deflected(self) -> bool:
        return bool(self.seen) and self.seen[-1][1] != NEUTRAL


def start(exe: Path, pwm: str, *extra: str) -> TargetProcess:
    t = TargetProcess(exe, pwm, lockstep=False, extra_args=list(extra))
    t.start()
    return t


def fly(t: TargetProcess, deflected: object) -> None:
    """Arm with the controller on and full stick until the flaps are off neutral."""
    assert callable(deflected)
    assert wait_for(lambda: int(t.status()["can_frames"]) > 20)
    t.set_operator(STICK, 1.0, 1.0)
    t.command("arm")
    assert wait_for(lambda: t.status()["state"] == "ACTIVE"), t.status()
    assert wait_for(deflected), t.status()


def freeze(t: TargetProcess, seconds: float) -> None:
    assert t.proc is not None
    os.kill(t.proc.pid, signal.SIGSTOP)
    time.sleep(seconds)
    os.kill(t.proc.pid, signal.SIGCONT)


def gap_index(seen: list[tuple[int, tuple[int, ...]]]) -> int:
    """Index of the datagram after the longest silence."""
    gaps = [seen[i][0] - seen[i - 1][0] for i in range(1, len(seen))]
    return 1 + gaps.index(max(gaps))


def test_a_freeze_is_a_step_gap_fault_with_the_measured_gap(exe: Path, daq: CanDaq) -> None:
    """300 ms SIGSTOP while ACTIVE; --overrun-limit 0 (the VM recipe) does not switch the
    time check off; the watchdog is off so that the first datagram after the freeze is the
    loop's own."""
    sink = PwmSink()
    t = start(exe, sink.spec, "--overrun-limit", "0", "--max-step-gap-ms", "150",
              "--watchdog-ms", "0")
    feeder = Feeder(t, daq)
    try:
        fly(t, sink.deflected)
        freeze(t, 0.3)
        assert wait_for(lambda: t.status()["state"] == "FAULT"), t.status()
        st = t.status()
        assert st["faults"] == "STEP_GAP", st
        assert int(st["fault_gap_us"]) > 150_000, st  # the gap it measured, over its limit
        seen = list(sink.seen)
        k = gap_index(seen)
        assert seen[k - 1][1] != NEUTRAL and seen[k][1] == NEUTRAL, seen[k - 3:k + 3]
    finally:
        feeder.close()
        t.stop()
        sink.close()


def test_daq_queued_during_a_freeze_does_not_count_as_fresh(exe: Path, daq: CanDaq) -> None:
    """700 ms freeze with the feeder sending all along, DAQ timeout 500 ms: the age is
    measured in time before the queue is drained, so the queued frames do not hide it."""
    sink = PwmSink()
    t = start(exe, sink.spec, "--overrun-limit", "0", "--max-step-gap-ms", "5000",
              "--watchdog-ms", "0")
    feeder = Feeder(t, daq)
    try:
        fly(t, sink.deflected)
        freeze(t, 0.7)
        assert wait_for(lambda: t.status()["state"] == "FAULT"), t.status()
        assert t.status()["faults"] == "DAQ_TIMEOUT"
    finally:
        feeder.close()
        t.stop()
        sink.close()


def _xcp(sock: socket.socket, packet: bytes) -> None:
    sock.send(struct.pack("<HH", len(packet), 0) + packet)


def test_queued_host_packets_do_not_refresh_the_link_after_a_freeze(
        exe: Path, daq: CanDaq, tmp_path: Path) -> None:
    """A host sending its authenticated heartbeat every 10 ms, link timeout 200 ms, a 300 ms
    freeze: the heartbeats queued meanwhile arrive at once, but the link's age is a time:
    HOST_LINK."""
    secret = bytes.fromhex("ab" * 32)
    key = tmp_path / "xcp.key"
    key.write_text(secret.hex() + "\n")
    port = free_udp_port()
    sink = PwmSink()
    t = start(exe, sink.spec, "--xcp", f"127.0.0.1:{port}", "--key", str(key),
              "--link-timeout-ms", "200", "--allow-cmd-port-control", "--overrun-limit", "0",
              "--max-step-gap-ms", "5000", "--watchdog-ms", "0")
    feeder = Feeder(t, daq)
    try:
        with SupervisingHost(port, secret):
            fly(t, sink.deflected)
            assert t.status()["xcp_connected"] == "1"
            freeze(t, 0.3)  # the heartbeats queue meanwhile
            assert wait_for(lambda: t.status()["state"] == "FAULT"), t.status()
            assert t.status()["faults"] == "HOST_LINK"
    finally:
        feeder.close()
        t.stop()
        sink.close()


def _watchdog_report(output: str) -> int:
    """The silence (us) the watchdog measured, from its one line."""
    line = next(ln for ln in output.splitlines() if ln.startswith("sewt-watchdog:"))
    return int(line.split("heartbeat silent ")[1].split(" us")[0])


def test_target_killed_watchdog_drives_udp_pwm_neutral(exe: Path, daq: CanDaq) -> None:
    sink = PwmSink()
    t = start(exe, sink.spec, "--max-step-gap-ms", "5000", "--watchdog-ms", str(WATCHDOG_MS))
    feeder = Feeder(t, daq)
    try:
        fly(t, sink.deflected)
        assert t.proc is not None
        t.proc.send_signal(signal.SIGKILL)
        t.proc.wait(timeout=10)
        assert wait_for(lambda: sink.seen[-1][1] == NEUTRAL), sink.seen[-3:]
        time.sleep(0.05)  # nothing may follow the neutral datagram
        seen = list(sink.seen)
        live = max(i for i, (_, duty) in enumerate(seen) if duty != NEUTRAL)
        assert all(duty == NEUTRAL for _, duty in seen[live + 1:])
        after_ms = (seen[live + 1][0] - seen[live][0]) / 1e6
        assert after_ms <= WATCHDOG_MS + LOOK_MS + MARGIN_MS, after_ms
    finally:
        feeder.close()
        out = t.stop()
        sink.close()
    assert _watchdog_report(out) <= SILENCE_MAX_US, out[-400:]


def test_target_killed_watchdog_drives_sysfs_neutral(exe: Path, daq: CanDaq,
                                                     tmp_path: Path) -> None:
    """Channel 0's duty_cycle is a FIFO read by the test: every write, in order."""
    root = make_sysfs_tree(tmp_path / "pwm")
    fifo = root / "pwmchip0" / "pwm0" / "duty_cycle"
    fifo.unlink()
    os.mkfifo(fifo)
    reader = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)
    lines: list[int] = []

    def drain() -> None:
        buf = b""
        while True:
            try:
                chunk = os.read(reader, 4096)
            except BlockingIOError:
                chunk = b""
            buf += chunk
            *done, buf = buf.split(b"\n")
            lines.extend(int(v) for v in done if v)
            if not chunk:
                return

    t = start(exe, f"sysfs:{root}", "--max-step-gap-ms", "5000", "--watchdog-ms",
              str(WATCHDOG_MS))
    feeder = Feeder(t, daq)
    try:
        fly(t, lambda: (drain(), bool(lines) and lines[-1] != NEUTRAL[0])[1])
        assert t.proc is not None
        t.proc.send_signal(signal.SIGKILL)
        t.proc.wait(timeout=10)
        assert wait_for(lambda: (drain(), lines[-1] == NEUTRAL[0])[1]), lines[-5:]
        for i in (1, 2, 3):
            assert (root / "pwmchip0" / f"pwm{i}" / "duty_cycle").read_text() == "760000\n"
    finally:
        feeder.close()
        out = t.stop()
        os.close(reader)
    assert _watchdog_report(out) <= SILENCE_MAX_US, out[-400:]


def test_frozen_loop_watchdog_neutral_then_watchdog_fault(exe: Path, daq: CanDaq) -> None:
    """SIGSTOP: the process lives, its heartbeat stops; the watchdog goes neutral after its
    time, and the loop, resumed, latches the WATCHDOG fault instead of moving the flaps."""
    sink = PwmSink()
    t = start(exe, sink.spec, "--overrun-limit", "0", "--max-step-gap-ms", "5000",
              "--watchdog-ms", str(WATCHDOG_MS))
    feeder = Feeder(t, daq)
    try:
        fly(t, sink.deflected)
        freeze(t, 0.3)
        assert wait_for(lambda: t.status()["state"] == "FAULT"), t.status()
        st = t.status()
        assert st["faults"] == "WATCHDOG", st
        assert int(st["watchdog_silence_us"]) <= SILENCE_MAX_US, st
        seen = list(sink.seen)
        live = max(i for i, (_, duty) in enumerate(seen) if duty != NEUTRAL)
        # the watchdog's neutral datagram, then (after the freeze) the loop's own, neutral
        assert (seen[live + 1][0] - seen[live][0]) / 1e6 <= WATCHDOG_MS + LOOK_MS + MARGIN_MS
        assert gap_index(seen) > live + 1  # the long silence came after the neutral
    finally:
        feeder.close()
        t.stop()
        sink.close()
