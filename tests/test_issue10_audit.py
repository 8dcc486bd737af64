"""Gaps the issue-10 audit found (docs/supervisor.md, "Issue 10: each item's test"), against
the real sewt-target in lockstep with a temporary sysfs PWM tree:

- item 17: `quit` on the local command port is unauthenticated on purpose (docs/target.md):
  it must be what the documentation says, a clean stop with every flap written neutral,
  even while ACTIVE, and under `--xcp` it is the one command besides status/tick that the
  text port still takes (arm is refused there);
- item 5 and the soak's "PWM steps lost": the watchdog's neutral datagrams carry step
  0xFFFFFFFF every time it trips (the first trip only did: the HAL counted the field up, so
  the second trip sent step 0, which a receiver takes for a new target and a gap)."""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets
import signal
import socket
import struct
import time
from pathlib import Path

import can
import pytest

from sewt.codegen.build_target import build_target
from sewt.codegen.config import Config
from sewt.codegen.interfaces import CanDaq, build_interfaces
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import Layout
from sewt.host.target_lockstep import (
    StepResult,
    TargetProcess,
    daq_frames,
    free_udp_port,
    make_sysfs_tree,
    parse_pwm_datagram,
)
from sewt.host.xcp_client import A2l

NEUTRAL_NS = 760000
STICK = 0.2617993877991494
CHANNELS = ["balance_mx", "acc1", "acc2", "acc3", "acc4"]


@pytest.fixture(scope="module")
def target_exe(default_lib: ModelLibrary, default_layout: Layout) -> Path:
    return build_target(default_layout.gen, default_layout.root, "cc")


@pytest.fixture
def daq() -> CanDaq:
    return build_interfaces(Config()).can


def _frames(daq: CanDaq) -> list[can.Message]:
    return daq_frames(daq, dict.fromkeys(CHANNELS, 100))


def _step(t: TargetProcess, daq: CanDaq) -> StepResult:
    t.send_frames(_frames(daq))
    return t.tick()


def _duties(root: Path) -> list[int]:
    return [int((root / "pwmchip0" / f"pwm{i}" / "duty_cycle").read_text()) for i in range(4)]


def test_quit_while_active_is_a_clean_stop_with_every_flap_neutral(
        target_exe: Path, tmp_path: Path, daq: CanDaq) -> None:
    root = make_sysfs_tree(tmp_path / "pwm")
    t = TargetProcess(target_exe, f"sysfs:{root}", lockstep=True)
    t.start()
    try:
        t.set_operator(STICK, 1.0, 1.0)
        _step(t, daq)
        t.command("arm")
        for _ in range(3000):  # past the engagement fade: the flaps are deflected
            r = _step(t, daq)
            if any(d != NEUTRAL_NS for d in r.pulse_ns):
                break
        assert r.state == "ACTIVE" and any(d != NEUTRAL_NS for d in _duties(root)), r
        assert t.ask("quit") == "bye"  # no key: the local port's clean stop
        assert t.proc is not None
        assert t.proc.wait(timeout=10) == 0
        assert _duties(root) == [NEUTRAL_NS] * 4
    finally:
        out = t.stop()
    assert " steps, " in out  # and it printed its exit statistics


def test_under_xcp_the_text_port_quits_but_does_not_arm(target_exe: Path,
                                                         tmp_path: Path) -> None:
    key = tmp_path / "xcp.key"
    key.write_text(secrets.token_hex(32) + "\n")
    root = make_sysfs_tree(tmp_path / "pwm")
    t = TargetProcess(target_exe, f"sysfs:{root}", lockstep=True,
                      extra_args=["--xcp", f"127.0.0.1:{free_udp_port()}", "--key", str(key)])
    t.start()
    try:
        assert t.ask("arm").startswith("error: operator commands come over XCP")
        assert t.ask("quit") == "bye"
        assert t.proc is not None and t.proc.wait(timeout=10) == 0
        assert _duties(root) == [NEUTRAL_NS] * 4
    finally:
        t.stop()


def test_every_watchdog_trip_sends_the_watchdog_step(target_exe: Path) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as pwm:
        pwm.bind(("127.0.0.1", 0))
        pwm.settimeout(5.0)
        t = TargetProcess(target_exe, f"udp:127.0.0.1:{pwm.getsockname()[1]}", lockstep=False,
                          extra_args=["--no-rt", "--watchdog-ms", "20", "--overrun-limit", "0",
                                      "--max-step-gap-ms", "5000"])
        t.start()
        try:
            assert t.proc is not None
            watchdog_steps: list[int] = []
            for _ in range(3):  # three freezes: three trips
                pwm.recv(64)  # the loop runs
                trips = int(t.status()["watchdog_trips"])  # (a slow start may trip once)
                os.kill(t.proc.pid, signal.SIGSTOP)
                time.sleep(0.3)  # well past the 20 ms
                pwm.setblocking(False)
                seen = []
                try:
                    while True:
                        seen.append(parse_pwm_datagram(pwm.recv(64)).step)
                except BlockingIOError:
                    pass
                pwm.settimeout(5.0)
                os.kill(t.proc.pid, signal.SIGCONT)
                assert int(t.status()["watchdog_trips"]) == trips + 1  # it tripped, once
                watchdog_steps.append(seen[-1])  # while frozen only the watchdog sends
            assert watchdog_steps == [0xFFFFFFFF] * 3, watchdog_steps
        finally:
            t.stop()


# ---- the live target's XCP session rules (items 10, 13, 16, 17), raw XCP on UDP ---------------

SECRET = bytes(range(0x20, 0x40))  # 32 bytes
RES_CAL_PAG, RES_DAQ = 0x01, 0x04
ERR_ACCESS_LOCKED = 0x25
EV_SESSION_TERMINATED = b"\xfd\x07"


class RawMaster:
    """A master on a UDP socket: commands one at a time; what else arrives is kept apart
    (DTOs in `dtos`, events in `events`)."""

    def __init__(self, port: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.settimeout(5.0)
        self.sock.connect(("127.0.0.1", port))
        self.dtos: list[bytes] = []
        self.events: list[bytes] = []

    def close(self) -> None:
        self.sock.close()

    def _take(self, data: bytes) -> bytes | None:
        packet = data[4:4 + struct.unpack("<H", data[:2])[0]]
        if packet[:1] in (b"\xff", b"\xfe"):
            return packet
        (self.events if packet[:1] == b"\xfd" else self.dtos).append(packet)
        return None

    def send(self, *packets: bytes) -> None:
        self.sock.send(b"".join(struct.pack("<HH", len(p), 0) + p for p in packets))

    def answer(self) -> bytes:
        while True:
            res = self._take(self.sock.recv(2048))
            if res is not None:
                return res

    def xcp(self, packet: bytes) -> bytes:
        self.send(packet)
        return self.answer()

    def drain(self, seconds: float = 0.0) -> None:
        """Keep what arrives for `seconds` (at least what is queued already)."""
        self.sock.settimeout(0.05)
        end = time.monotonic() + seconds
        try:
            while True:
                try:
                    if self._take(self.sock.recv(2048)) is not None:
                        raise AssertionError("an answer nobody asked for")
                except TimeoutError:
                    if time.monotonic() >= end:
                        return
                if time.monotonic() >= end + 1.0:  # a DAQ stream never pauses
                    return
        finally:
            self.sock.settimeout(5.0)

    def unlock(self, resource: int, secret: bytes = SECRET) -> bytes:
        seed = self.xcp(bytes([0xF8, 0x00, resource]))
        assert seed[:2] == b"\xff\x20", seed.hex()
        key = hmac.new(secret, seed[2:34], hashlib.sha256).digest()
        return self.xcp(bytes([0xF7, len(key)]) + key)

    def upload(self, address: int, size: int) -> bytes:
        return self.xcp(struct.pack("<BBBBI", 0xF4, size, 0, 0, address))  # SHORT_UPLOAD

    def u32(self, address: int) -> int:
        res = self.upload(address, 4)
        assert res[:1] == b"\xff", res.hex()
        return int(struct.unpack("<I", res[1:5])[0])

    def daq_list(self, address: int, size: int) -> list[bytes]:
        """One list, one ODT, one entry (address, size) on event 0 with timestamps; the
        answers of FREE_DAQ .. SET_DAQ_LIST_MODE (START_STOP is the caller's)."""
        return [self.xcp(p) for p in (
            b"\xd6", b"\xd5\x00\x01\x00", b"\xd4\x00\x00\x00\x01", b"\xd3\x00\x00\x00\x00\x01",
            b"\xe2\x00\x00\x00\x00\x00",
            bytes([0xE1, 0xFF, size, 0]) + struct.pack("<I", address),
            b"\xe0\x10" + struct.pack("<HHBB", 0, 0, 1, 0))]

    def counters(self) -> list[int]:
        """tm.step_counter of every DTO kept (PID, 4-byte timestamp, the counter)."""
        return [int(struct.unpack("<I", d[5:9])[0]) for d in self.dtos]


@pytest.fixture
def a2l(target_exe: Path) -> A2l:
    return A2l.load(target_exe.parent / "sewt-target.a2l")


def _xcp_target(exe: Path, tmp_path: Path, *extra: str) -> tuple[TargetProcess, int, Path]:
    """A free-running target serving XCP (it polls XCP every step), UDP PWM to a sink."""
    key = tmp_path / "xcp.key"
    key.write_text(SECRET.hex() + "\n")
    port = free_udp_port()
    root = make_sysfs_tree(tmp_path / "pwm")
    t = TargetProcess(exe, f"sysfs:{root}", lockstep=False,
                      extra_args=["--xcp", f"127.0.0.1:{port}", "--key", str(key), "--no-rt",
                                  "--watchdog-ms", "0", "--overrun-limit", "0", *extra])
    return t, port, root


def test_every_a2l_measurement_is_readable_and_nothing_with_a_pointer(
        target_exe: Path, tmp_path: Path, a2l: A2l) -> None:
    """Item 17 keeps pointers out of readable memory by registering only pointer-free parts
    of the target; every MEASUREMENT the A2L describes must still be one of them (the
    loop's percentiles tet_pct/wake_latency_pct were not: `record` of every measurement
    was refused with ERR_ACCESS_DENIED at WRITE_DAQ)."""
    t, port, _ = _xcp_target(target_exe, tmp_path)
    with t:
        m = RawMaster(port)
        try:
            assert m.xcp(b"\xff\x00")[:1] == b"\xff"
            refused = [s.name for s in a2l.signals.values()
                       if s.kind == "MEASUREMENT" and m.upload(s.address, s.size)[:1] != b"\xff"]
            assert refused == []
        finally:
            m.close()


def test_a_silent_master_keeps_its_session_and_daq_while_disarmed(
        target_exe: Path, tmp_path: Path, a2l: A2l) -> None:
    """Item 10: a master that says nothing for ten link timeouts while DISARMED keeps its
    session and its DAQ list (before: dropped at the link timeout, without an event, and
    the DTOs stopped). The DTOs of the step counter keep coming through the silence."""
    t, port, _ = _xcp_target(target_exe, tmp_path, "--link-timeout-ms", "50")
    with t:
        m = RawMaster(port)
        try:
            assert m.xcp(b"\xff\x00")[:1] == b"\xff"
            assert m.unlock(RES_DAQ)[:1] == b"\xff"
            assert m.daq_list(a2l["tm.step_counter"].address, 4) == [b"\xff"] * 7
            assert m.xcp(b"\xde\x01\x00\x00")[:1] == b"\xff"  # START
            m.drain(0.5)  # silent: 10 x the link timeout, only receiving
            seen = len(m.dtos)
            status = m.xcp(b"\xfd")  # GET_STATUS: still our session, DAQ running
            assert status[0] == 0xFF and status[1] & 0x40, status.hex()  # DAQ_RUNNING
            m.drain(0.1)
            assert len(m.dtos) > seen and m.events == []
            counters = m.counters()
            assert counters == sorted(set(counters)), "each step's sample once"
            assert t.status()["xcp_connected"] == "1"
            assert m.u32(a2l["xcp.sessions_terminated"].address) == 0
        finally:
            m.close()


def test_the_target_says_session_terminated_before_it_ends_a_session(
        target_exe: Path, tmp_path: Path, a2l: A2l) -> None:
    """Item 10: when the slave ends a session it first sends EV_SESSION_TERMINATED: after
    a wrong key (the answer, then the event), and at the target's exit (`quit`) to the
    master connected then. (Pre-emption: tests/test_e2e_host.py, the squatter.)"""
    t, port, root = _xcp_target(target_exe, tmp_path)
    with t:
        m = RawMaster(port)
        try:
            assert m.xcp(b"\xff\x00")[:1] == b"\xff"
            assert m.unlock(RES_CAL_PAG, secret=b"\x00" * 32) == bytes([0xFE, ERR_ACCESS_LOCKED])
            m.drain()
            assert m.events == [EV_SESSION_TERMINATED]
            assert m.xcp(b"\xff\x00")[:1] == b"\xff"  # a new session
            assert m.u32(a2l["xcp.sessions_terminated"].address) == 1
            assert t.ask("quit") == "bye"
            assert t.proc is not None and t.proc.wait(timeout=10) == 0
            m.drain()
            assert m.events == [EV_SESSION_TERMINATED] * 2
        finally:
            m.close()
    assert _duties(root) == [NEUTRAL_NS] * 4


def test_packed_guesses_get_one_answer_and_the_daq_needs_its_own_unlock(
        target_exe: Path, tmp_path: Path, a2l: A2l) -> None:
    """Items 13 and 16 on the live target. A datagram packed with GET_SEED/UNLOCK pairs is
    one guess at most: the first GET_SEED is answered, the rest dropped and counted
    (`key_cmds_dropped`), no UNLOCK of it is tried. Calibration unlocked, every DAQ
    configuration command is still ERR_ACCESS_LOCKED until the DAQ resource's own seed &
    key; then a list started twice (START_STOP_DAQ_LIST, then SELECT + START_STOP_SYNCH)
    sends its ODT once per step, never more (the DTO rate is what the lists need)."""
    t, port, _ = _xcp_target(target_exe, tmp_path)
    stats = {n: a2l[f"xcp.{n}"].address for n in ("key_cmds_dropped", "unlock_failures")}
    with t:
        m = RawMaster(port)
        try:
            assert m.xcp(b"\xff\x00")[:1] == b"\xff"
            assert m.unlock(RES_CAL_PAG)[:1] == b"\xff"  # unlocked: packing is allowed now
            guess = b"\xf7\x20" + bytes(32)
            m.send(*[b"\xf8\x00\x04", guess] * 8)
            assert m.answer()[:2] == b"\xff\x20"  # the first GET_SEED's seed
            m.drain(0.2)
            assert m.events == []  # no UNLOCK tried: no wrong key, the session stands
            assert m.u32(stats["key_cmds_dropped"]) == 1
            assert m.u32(stats["unlock_failures"]) == 0
            counter = a2l["tm.step_counter"].address
            locked = m.daq_list(counter, 4)
            assert locked == [bytes([0xFE, ERR_ACCESS_LOCKED])] * 7, [r.hex() for r in locked]
            assert m.unlock(RES_DAQ) == b"\xff\x00"  # nothing protected any more
            assert m.daq_list(counter, 4) == [b"\xff"] * 7
            assert m.xcp(b"\xde\x01\x00\x00")[:1] == b"\xff"  # START
            assert m.xcp(b"\xde\x02\x00\x00")[:1] == b"\xff"  # SELECT (it runs already)
            assert m.xcp(b"\xdd\x01") == b"\xff"  # START_STOP_SYNCH start selected
            m.drain(0.3)
            counters = m.counters()
            assert len(counters) > 10 and len(counters) == len(set(counters)), counters[:20]
            assert m.xcp(b"\xdd\x00") == b"\xff"  # stop all
        finally:
            m.close()


def test_the_supervising_hosts_own_disconnect_while_armed_is_host_link(
        target_exe: Path, tmp_path: Path, daq: CanDaq) -> None:
    """Item 10: while ARMED/ACTIVE the loss of the supervising session is the HOST_LINK
    fault, its own authenticated DISCONNECT included (before: "a clean DISCONNECT is not a
    loss", and a one-shot verb left the target ACTIVE unsupervised). Lockstep: from the
    step that handles the DISCONNECT on, FAULT with neutral pulses."""
    from test_host_target_xcp import _client, _while_ticking

    key = tmp_path / "xcp.key"
    key.write_text(SECRET.hex())
    port = free_udp_port()
    root = make_sysfs_tree(tmp_path / "pwm")
    args = ["--xcp", f"127.0.0.1:{port}", "--key", str(key), "--allow-cmd-port-control"]
    with TargetProcess(target_exe, f"sysfs:{root}", lockstep=True, extra_args=args) as t:
        host = _client(target_exe, port, SECRET)
        _while_ticking(t, host.__enter__)
        _while_ticking(t, host.unlock)
        _while_ticking(t, host.heartbeat)
        t.set_operator(STICK, 1.0, 1.0)
        t.command("arm")
        for _ in range(3000):  # the engaged controller fades in from neutral
            r = _step(t, daq)
            if any(d != NEUTRAL_NS for d in r.pulse_ns):
                break
        assert r.state == "ACTIVE" and any(d != NEUTRAL_NS for d in r.pulse_ns), r
        _while_ticking(t, host.heartbeat)
        _while_ticking(t, host.close)  # AUTH_DISCONNECT: accepted, the session ends
        r = _step(t, daq)
        assert r.state == "FAULT" and r.pulse_ns == [NEUTRAL_NS] * 4, r
        assert t.status()["faults"] == "HOST_LINK"
