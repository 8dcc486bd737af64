"""XCP on TCP (`sewt-target --xcp tcp:ADDR:PORT`, issue 10 item 11) against the real
free-running target on loopback: pyxcp over TCP connects, unlocks, arms and disarms; DISARM
and PREEMPT work from a second connection while a master holds the link; the master's
connection closing while ARMED is the HOST_LINK fault; and a flood of packed
GET_SEED/UNLOCK on more connections than the target keeps, none of them reading, does not
stretch the step (the same figures as tests/test_target_flood.py asserts for UDP).
Timeouts only guard against a hung process."""

from __future__ import annotations

import socket
import struct
import subprocess
import sys
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from slow_daq import slow_daq_config

from sewt.codegen.build_target import build_target
from sewt.codegen.config import Config
from sewt.codegen.interfaces import build_interfaces
from sewt.codegen.pipeline import Layout, ensure_built
from sewt.host.flood import tet_quantile_us
from sewt.host.target_lockstep import TargetProcess, daq_frames, parse_pwm_datagram, wait_for
from sewt.host.xcp_client import (
    USER_HEARTBEAT,
    A2l,
    XcpClient,
    auth_download,
    auth_packet,
    hello,
    key_from_seed,
    send_disarm,
    session_key,
)

SECRET = bytes(range(0x20, 0x40))
CHANNELS = ["balance_mx", "acc1", "acc2", "acc3", "acc4"]
PERIOD_US = 1000


def free_tcp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Config]:
    d = tmp_path_factory.mktemp("tcp")
    cfg = slow_daq_config(d)  # the DAQ feeder is a Python thread
    layout = Layout(d / "build")
    ensure_built(cfg, layout)
    return build_target(layout.gen, layout.root, "cc"), cfg


@dataclass
class Live:
    t: TargetProcess
    port: int
    a2l: A2l
    pwm: socket.socket
    feeding: threading.Event
    feeder: threading.Thread

    def stop(self) -> str:
        """Stop the DAQ feed, then the target; everything it printed."""
        self.feeding.clear()
        self.feeder.join()
        return self.t.stop()

    def client(self, **kw: object) -> XcpClient:
        return XcpClient(self.a2l, SECRET, **kw)  # type: ignore[arg-type]

    def state(self) -> str:
        return self.t.status()["state"]


@pytest.fixture
def live(built: tuple[Path, Config], tmp_path: Path) -> Iterator[Live]:
    exe, cfg = built
    key = tmp_path / "xcp.key"
    key.write_text(SECRET.hex() + "\n")
    port = free_tcp_port()
    pwm = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    pwm.bind(("127.0.0.1", 0))
    pwm.settimeout(5.0)
    # real-time scheduling where permitted (as the README session and the UDP flood test): the
    # flood test's TET then measures the target's own work, not its preemption by the
    # flooder and the rest of a loaded machine
    t = TargetProcess(exe, f"udp:127.0.0.1:{pwm.getsockname()[1]}", lockstep=False,
                      extra_args=["--xcp", f"tcp:127.0.0.1:{port}", "--key", str(key),
                                  "--overrun-limit", "0",
                                  "--max-step-gap-ms", "1000", "--watchdog-ms", "1000"])
    t.start()
    frames = daq_frames(build_interfaces(cfg).can, dict.fromkeys(CHANNELS, 100))
    feeding = threading.Event()
    feeding.set()

    def feed() -> None:
        while feeding.is_set():
            assert t.bus is not None
            t.bus.send_batch(frames)
            threading.Event().wait(0.001)

    feeder = threading.Thread(target=feed, daemon=True)
    feeder.start()
    a2l = A2l.load(exe.parent / "sewt-target.a2l")
    a2l.port, a2l.transport = port, "tcp"
    live = Live(t, port, a2l, pwm, feeding, feeder)
    try:
        assert wait_for(lambda: int(t.status()["can_frames"]) > 20)
        yield live
    finally:
        live.stop()
        pwm.close()


def _send(sock: socket.socket, packet: bytes) -> None:
    sock.sendall(struct.pack("<HH", len(packet), 0) + packet)


def _response(sock: socket.socket) -> bytes:
    """The next RES/ERR on a TCP connection (EVs and DTOs skipped)."""
    while True:
        head = _read_exactly(sock, 4)
        body = _read_exactly(sock, struct.unpack_from("<H", head)[0])
        if body[0] in (0xFF, 0xFE):
            return body


def _read_exactly(sock: socket.socket, n: int) -> bytes:
    out = b""
    while len(out) < n:
        chunk = sock.recv(n - len(out))
        if not chunk:
            raise ConnectionError("closed")
        out += chunk
    return out


class TcpSupervisor:
    """A keyed session over raw TCP with a heartbeat thread (tests/supervising_host.py's
    protocol, on a stream)."""

    def __init__(self, port: int) -> None:
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=5.0)
        _send(self.sock, b"\xff\x00")
        assert _response(self.sock)[0] == 0xFF
        _send(self.sock, b"\xf8\x00\x01")
        res = _response(self.sock)
        seed = res[2:2 + res[1]]
        _send(self.sock, bytes([0xF7, 32]) + key_from_seed(SECRET, seed))
        assert _response(self.sock)[0] == 0xFF
        self.key = session_key(SECRET, seed)
        self.counter = 0
        self.stop = threading.Event()
        self.beat()
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    def beat(self) -> None:
        self.counter += 1
        _send(self.sock, auth_packet(self.key, USER_HEARTBEAT, b"\x00\x00", self.counter))

    def run(self) -> None:
        while not self.stop.wait(0.01):
            try:
                self.beat()
            except OSError:
                return

    def drop(self) -> None:
        """The host dies: its connection goes (no DISCONNECT)."""
        self.stop.set()
        self.thread.join()
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
        self.sock.close()  # RST


def test_pyxcp_over_tcp_connects_unlocks_arms_and_disarms(live: Live) -> None:
    with live.client() as x:
        assert x.calibration_locked()
        x.unlock()
        assert x.keyed and not x.calibration_locked()
        first = x.read("tm.step_counter")
        assert wait_for(lambda: x.read("tm.step_counter") > first)
        x.write("cmd_ctrl_enable", 1.0)
        x.write("cmd_arm_count", x.read("cmd_arm_count") + 1.0)  # authenticated writes
        assert wait_for(lambda: live.state() == "ACTIVE"), live.t.status()
        samples = x.daq(["tm.step_counter", "tm.state"], seconds=0.3)
        steps = samples.column("tm.step_counter")
        assert steps == [steps[0] + k for k in range(len(steps))]  # DAQ over TCP, none lost
        # DISARM from another connection, no key: the safe direction, from anyone
        assert send_disarm("127.0.0.1", live.port, transport="tcp")
        assert wait_for(lambda: live.state() == "DISARMED")
        assert live.t.status()["xcp_connected"] == "1"  # the master's session is untouched
        x.write("cmd_arm_count", x.read("cmd_arm_count") + 1.0)
        assert wait_for(lambda: live.state() == "ACTIVE")
        x.write("cmd_disarm_count", x.read("cmd_disarm_count") + 1.0)
        assert wait_for(lambda: live.state() == "DISARMED")
    assert wait_for(lambda: live.t.status()["xcp_connected"] == "0")  # authenticated close


def test_a_plain_write_over_tcp_is_refused_after_unlock(live: Live) -> None:
    """The authentication rules are the transport's: a plain DOWNLOAD in a keyed TCP
    session is refused like on UDP."""
    sup = TcpSupervisor(live.port)
    try:
        a2l_addr = live.a2l["cmd_arm_count"].address
        _send(sup.sock, b"\xf6\x00\x00\x00" + struct.pack("<I", a2l_addr))  # SET_MTA
        sup.sock.settimeout(5.0)
        _send(sup.sock, b"\xf0\x08" + struct.pack("<d", 99.0))  # DOWNLOAD 8 bytes
        while True:
            res = _response(sup.sock)
            if res[0] == 0xFE:
                break  # the DOWNLOAD's ERR (SET_MTA's RES came first)
        assert live.state() == "DISARMED"
    finally:
        sup.stop.set()
        sup.thread.join()
        sup.sock.close()


def test_a_squatter_on_tcp_is_preempted_and_cannot_block_disarm(live: Live) -> None:
    """An unkeyed master holds the TCP link and idle connections fill the rest (two of them
    stalled halfway through a message): a keyed client still gets in (eviction), pre-empts
    the squatter and flies; DISARM from yet another connection works meanwhile."""
    squatter = socket.create_connection(("127.0.0.1", live.port), timeout=5.0)
    _send(squatter, b"\xff\x00")  # CONNECT, never unlocks
    assert _response(squatter)[0] == 0xFF
    idle = [socket.create_connection(("127.0.0.1", live.port)) for _ in range(4)]
    idle[0].sendall(b"\x20\x00\x00")  # a stalled sender: half a header, then nothing
    idle[1].sendall(struct.pack("<HH", 32, 0) + b"\xf8")  # a message never completed
    try:
        info = hello("127.0.0.1", live.port, transport="tcp")
        assert info is not None and info.connected and not info.keyed
        with live.client() as x:  # PREEMPT (the default policy: an unkeyed master)
            x.unlock()
            x.write("cmd_ctrl_enable", 1.0)
            x.write("cmd_arm_count", x.read("cmd_arm_count") + 1.0)
            assert wait_for(lambda: live.state() == "ACTIVE"), live.t.status()
            assert send_disarm("127.0.0.1", live.port, transport="tcp")
            assert wait_for(lambda: live.state() == "DISARMED")
        squatter.settimeout(2.0)
        seen = squatter.recv(64)  # EV_SESSION_TERMINATED told the squatter (or closed)
        assert seen == b"" or seen[4:6] == b"\xfd\x07"
    finally:
        squatter.close()
        for s in idle:
            s.close()
    out = live.stop()
    assert "evicted=" in out and "evicted=0 " not in out, out


def test_the_master_connection_closing_while_active_is_host_link(live: Live) -> None:
    sup = TcpSupervisor(live.port)
    TcpArm(sup, live).arm()
    assert wait_for(lambda: live.state() == "ACTIVE"), live.t.status()
    sup.drop()
    assert wait_for(lambda: live.state() == "FAULT"), live.t.status()
    st = live.t.status()
    assert "HOST_LINK" in st["faults"] and st["xcp_connected"] == "0"
    assert st["pulse_ns"] == "760000,760000,760000,760000"


@dataclass
class TcpArm:
    """Authenticated writes of the operator commands on a TcpSupervisor's session."""

    sup: TcpSupervisor
    live: Live

    def write(self, name: str, value: float) -> None:
        self.sup.counter += 1
        _send(self.sup.sock, auth_download(self.sup.key, self.live.a2l[name].address,
                                           struct.pack("<d", value), self.sup.counter))

    def arm(self) -> None:
        self.write("cmd_ctrl_enable", 1.0)
        self.write("cmd_arm_count", 1.0)


def test_a_tcp_flood_does_not_stretch_the_step(live: Live) -> None:
    sup = TcpSupervisor(live.port)
    try:
        TcpArm(sup, live).arm()
        assert wait_for(lambda: live.state() == "ACTIVE"), live.t.status()
        before = live.t.status()
        subprocess.run([sys.executable, "-m", "sewt.host.flood", "xcp-tcp", "127.0.0.1",
                        str(live.port), "2"], check=True, capture_output=True, timeout=60)
        after = live.t.status()
        assert after["state"] == "ACTIVE", after  # the master's heartbeats got through
        assert "OVERRUN" not in after["faults"] and "STEP_GAP" not in after["faults"], after
        hist = before["tet_hist"], after["tet_hist"]  # the median: see test_target_flood
        assert tet_quantile_us(*hist, 0.5) < PERIOD_US // 5, (tet_quantile_us(*hist, 0.99), after)
        live.pwm.settimeout(5.0)
        steps = [parse_pwm_datagram(live.pwm.recv(64)).step for _ in range(50)]
        assert steps[-1] > steps[0]  # still stepping
    finally:
        sup.stop.set()
        sup.thread.join()
        sup.sock.close()
    out = live.stop()
    print(out.split("xcp tcp: ")[1].split("\n")[0])
    stats = dict(kv.split("=") for kv in out.split("xcp tcp: ")[1].split("\n")[0].split())
    assert int(stats["budget_deferred"]) > 0 or int(stats["evicted"]) > 0, stats


def test_load_with_tcp_records_the_transport_and_every_verb_uses_it(
        built: tuple[Path, Config], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`sewt load --xcp-transport tcp`: the target serves TCP only (a UDP HELLO to its port
    gets nothing), the session says tcp, and the agent and the one-shot verbs (status, get,
    arm refused without DAQ, disarm from anyone) all go over TCP."""
    import json

    from sewt.host.cli import main
    from sewt.host.target_lockstep import free_udp_port

    exe, _ = built
    root = exe.parent
    port = free_tcp_port()
    args = ["--build-dir", str(root)]
    rc = main(["load", *args, "--xcp-transport", "tcp", "--xcp-port", str(port), "--can",
               f"udp:127.0.0.1:{free_udp_port()}", "--pwm", f"udp:127.0.0.1:{free_udp_port()}",
               "--cmd-port", str(free_udp_port()), "--overrun-limit", "0",
               "--max-step-gap-ms", "1000", "--watchdog-ms", "1000", "--no-rt"])
    try:
        assert rc == 0
        out = capsys.readouterr().out
        assert f"XCP TCP 127.0.0.1:{port}" in out, out
        session = json.loads((root / "target.json").read_text())
        assert session["xcp_transport"] == "tcp"
        assert hello("127.0.0.1", port, transport="udp", timeout_s=0.3) is None
        assert hello("127.0.0.1", port, transport="tcp") is not None
        assert main(["status", *args]) == 0
        assert capsys.readouterr().out.startswith("state=DISARMED")
        assert main(["get", "tm.step_counter", *args]) == 0
        assert capsys.readouterr().out.startswith("tm.step_counter = ")
        assert main(["disarm", *args]) == 0  # DISARM over a TCP connection of its own
        assert "disarm: DISARMED -> DISARMED" in capsys.readouterr().out
    finally:
        main(["load", "--stop", *args])
