"""XCP end to end with real processes: the test slave (tests/c/xcp_test_slave.c) runs the
generated model at 1 kHz and serves XCP on a loopback UDP port; pyxcp is the master and
knows the target only through the generated A2L (endpoint, event, addresses, limits).

No wall-clock thresholds are asserted: timeouts below only guard against a hung process.
"""

from __future__ import annotations

import itertools
import json
import queue
import secrets
import select
import socket
import struct
import subprocess
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from pyxcp.types import XcpTimeoutError

from sewt.codegen.a2l import (
    Command,
    Extra,
    Image,
    Item,
    SymbolMap,
    XcpEndpoint,
    build_xcp_program,
    collect_items,
    render_a2l,
)
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import Layout
from sewt.host.xcp_client import A2l, XcpClient, XcpClientError, XcpTargetError, key_from_seed

SLAVE_C = Path(__file__).parent / "c" / "xcp_test_slave.c"
SYMBOLS = SymbolMap(
    inputs="sewt_xcp_in",
    outputs="sewt_xcp_out",
    states="sewt_xcp_model.x",
    params="sewt_xcp_params_shadow",
    params_active="sewt_xcp_model.p",
    extras=(
        Extra("step_counter", "sewt_xcp_step_counter", "1", "steps since start"),
        Extra("commit_step", "sewt_xcp_commit_step", "1", "first step using the last commit"),
        Extra("link_faults", "sewt_xcp_link_faults", "1", "latched host link losses"),
        Extra("overruns", "sewt_xcp_overruns", "1", "periods skipped after late wake-ups"),
        Extra("tet_ns", "sewt_xcp_tet_ns", "ns", "task execution time"),
        Extra("tet_max_ns", "sewt_xcp_tet_max_ns", "ns", "maximum task execution time"),
        Extra("tet_sum_ns", "sewt_xcp_tet_sum_ns", "ns", "sum of task execution times"),
        Extra("event_sum_ns", "sewt_xcp_event_sum_ns", "ns", "time in xcp_event, summed"),
        Extra("xcp", "sewt_xcp_slave.stats", "1", "XCP slave counters"),
        Extra("armed", "sewt_xcp_armed", "1", "armed (supervisor stand-in)"),
    ),
    commands=(
        Command("cmd.arm_request", "sewt_xcp_host_cmd_shadow.arm_request", 0.0, 1.0, "1"),
        Command(
            "cmd.stick_roll_rate_rad_s",
            "sewt_xcp_host_cmd_shadow.stick_roll_rate_rad_s",
            -0.5,
            0.5,
            "rad/s",
        ),
    ),
)


@dataclass(frozen=True)
class Built:
    exe: Path
    manifest: dict
    items: list[Item]


@pytest.fixture(scope="module")
def built(
    default_lib: ModelLibrary, default_layout: Layout, tmp_path_factory: pytest.TempPathFactory
) -> Built:
    layout = default_layout  # generated once per session (tests/conftest.py)
    exe = build_xcp_program(
        SLAVE_C, layout.gen, tmp_path_factory.mktemp("xcp_slave"), extra_flags=["-pthread"]
    )
    manifest = json.loads((layout.gen / "manifest.json").read_text())
    return Built(exe, manifest, collect_items(manifest, Image(exe), SYMBOLS))


class Slave:
    """The slave process; its stdout lines are collected by a thread."""

    def __init__(
        self, built: Built, tmp: Path, link_timeout_ms: int = 2000, tx_thread: bool = False
    ) -> None:
        self.secret = secrets.token_bytes(32)
        key_file = tmp / "xcp.key"
        key_file.write_text(self.secret.hex() + "\n")
        self.proc = subprocess.Popen(
            [
                *(str(built.exe), "--secret-file", str(key_file), "--port", "0"),
                *("--link-timeout-ms", str(link_timeout_ms)),
                *("--tx-thread", "1" if tx_thread else "0"),
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        self.mode = "deferred" if tx_thread else "inline"
        self.lines: queue.Queue[str] = queue.Queue()
        ready = self._readline(timeout=20.0)
        assert ready.startswith("READY port="), ready
        self.port = int(ready.split("=")[1])
        threading.Thread(target=self._pump, daemon=True).start()
        self.a2l_path = tmp / "sewt.a2l"
        self.a2l_path.write_text(
            render_a2l(built.manifest, built.items, XcpEndpoint(port=self.port))
        )

    def _readline(self, timeout: float) -> str:
        assert self.proc.stdout is not None
        ready, _, _ = select.select([self.proc.stdout], [], [], timeout)
        line = self.proc.stdout.readline() if ready else ""
        if not line:
            self.proc.kill()
            _, err = self.proc.communicate()
            raise RuntimeError(f"slave did not start: {err.strip()}")
        return line.strip()

    def _pump(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.put(line.strip())

    def wait_for(self, prefix: str, timeout: float = 20.0) -> str:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            try:
                line = self.lines.get(timeout=0.1)
            except queue.Empty:
                continue
            if line.startswith(prefix):
                return line
        raise AssertionError(f"slave never printed {prefix!r}")

    def client(self, secret: bytes | None = None, **kw: Any) -> XcpClient:
        """A pyxcp master configured from nothing but the A2L (and the key file)."""
        return XcpClient(A2l.load(self.a2l_path), self.secret if secret is None else secret,
                         **kw)

    def stop(self) -> None:
        self.proc.terminate()
        self.proc.wait(timeout=10)


@pytest.fixture
def slave(built: Built, tmp_path: Path) -> Iterator[Slave]:
    s = Slave(built, tmp_path)
    yield s
    s.stop()


@pytest.fixture(params=["inline", "deferred"])
def any_slave(built: Built, tmp_path: Path, request: pytest.FixtureRequest) -> Iterator[Slave]:
    """The slave sending from the step (inline) or through its sender thread (deferred)."""
    s = Slave(built, tmp_path, tx_thread=request.param == "deferred")
    s.mode = str(request.param)
    yield s
    s.stop()


def params_by_name(built: Built) -> dict[str, dict]:
    return {p["name"]: p for p in built.manifest["blocks"]["model"]["params"]}


# ---- measure and calibrate --------------------------------------------------------------------


def test_connects_with_only_the_a2l_and_reads(slave: Slave, built: Built) -> None:
    with slave.client() as xcp:
        assert xcp.read("balance_mx_raw") == 1000.0
        assert xcp.read("mx_wt_nm") == 1000.0 * params_by_name(built)["balance_mx_scale"]["value"]
        first = xcp.read("step_counter")
        assert xcp.read("step_counter") >= first  # the loop is running
        # every characteristic reads back its manifest default: the A2L addresses are right
        for name, p in params_by_name(built).items():
            assert xcp.read(name) == p["value"], name
            assert xcp.read(name + "_active") == p["value"], name


def test_parameter_write_takes_effect_at_the_next_step(slave: Slave) -> None:
    with slave.client() as xcp:
        assert xcp.calibration_locked()
        xcp.unlock()
        assert not xcp.calibration_locked()
        before = xcp.read("step_counter")
        names = ["step_counter", "balance_mx_scale_active", "mx_wt_nm"]
        res = xcp.daq(names, seconds=1.0, during=lambda: xcp.write("balance_mx_scale", 0.01))
        commit = xcp.read("commit_step")
        assert commit > before
        assert xcp.read("mx_wt_nm") == 10.0
        # in the 1 kHz stream: the sample of the commit step is the first with the new value,
        # and it already computed with it; the one before is entirely old
        steps = res.column("step_counter")
        k = steps.index(commit)
        old = {"balance_mx_scale_active": 0.005, "mx_wt_nm": 5.0}
        new = {"balance_mx_scale_active": 0.01, "mx_wt_nm": 10.0}
        pairs = [{n: res.sample(i)[n] for n in old} for i in range(len(steps))]
        assert all(p == old for p in pairs[:k])
        assert all(p == new for p in pairs[k:])


def test_out_of_bounds_write_is_rejected_by_the_target(slave: Slave, built: Built) -> None:
    hi = params_by_name(built)["flap_limit_rad"]["hi"]
    with slave.client() as xcp:
        xcp.unlock()
        with pytest.raises(XcpClientError):
            xcp.write("flap_limit_rad", hi * 2)  # the host refuses first ...
        with pytest.raises(XcpTargetError, match="OUT_OF_RANGE"):
            xcp.write_unchecked("flap_limit_rad", hi * 2)  # ... and so does the target
        with pytest.raises(XcpTargetError, match="OUT_OF_RANGE"):
            xcp.write_unchecked("flap_limit_rad", float("nan"))
        assert xcp.read("flap_limit_rad_active") == params_by_name(built)["flap_limit_rad"]["value"]
        assert xcp.read("xcp.writes_rejected") == 2


def test_write_without_unlock_is_rejected(slave: Slave, built: Built) -> None:
    with slave.client() as xcp:
        with pytest.raises(XcpTargetError, match="ACCESS_LOCKED"):
            xcp.write("k_rate_1_s", 8.0)
        assert xcp.read("k_rate_1_s_active") == params_by_name(built)["k_rate_1_s"]["value"]


def test_wrong_key_leaves_calibration_locked(slave: Slave, built: Built) -> None:
    xcp = slave.client(secret=b"guessed secret")
    with xcp, pytest.raises(XcpTargetError, match="ACCESS_LOCKED"):
        xcp.unlock()
    with slave.client(secret=b"") as xcp2:  # a new session: still locked
        assert xcp2.calibration_locked()
        with pytest.raises(XcpTargetError, match="ACCESS_LOCKED"):
            xcp2.write("k_rate_1_s", 8.0)
        assert xcp2.read("xcp.unlock_failures") == 1


def test_arming_and_references_are_protected_and_bounded(slave: Slave) -> None:
    with slave.client() as xcp:
        with pytest.raises(XcpTargetError, match="ACCESS_LOCKED"):
            xcp.write("cmd.arm_request", 1.0)
        xcp.unlock()
        with pytest.raises(XcpTargetError, match="OUT_OF_RANGE"):
            xcp.write_unchecked("cmd.arm_request", 2.0)
        with pytest.raises(XcpTargetError, match="OUT_OF_RANGE"):
            xcp.write_unchecked("cmd.stick_roll_rate_rad_s", 0.6)
        xcp.write("cmd.stick_roll_rate_rad_s", 0.25)
        xcp.write("cmd.arm_request", 1.0)
        deadline = time.monotonic() + 10.0  # guard only: the next step applies them
        while xcp.read("armed") != 1 and time.monotonic() < deadline:
            pass
        assert xcp.read("armed") == 1
        assert xcp.read("stick_roll_rate_rad_s") == 0.25  # the model input follows


def test_seed_and_key_is_hmac_sha256_of_the_deployed_secret() -> None:
    import hashlib
    import hmac

    seed, secret = bytes(range(32)), b"k" * 32
    assert key_from_seed(secret, seed) == hmac.new(secret, seed, hashlib.sha256).digest()


# ---- DAQ --------------------------------------------------------------------------------------


def test_daq_at_1khz_loses_no_sample(any_slave: Slave, built: Built) -> None:
    slave = any_slave
    model = built.manifest["blocks"]["model"]
    names = [
        "step_counter",
        *(s["name"] for k in ("inputs", "outputs", "states") for s in model[k]),
    ]
    with slave.client() as xcp:
        res = xcp.daq(names, seconds=3.0)
        dropped = xcp.read("xcp.dto_dropped")
        tet_max = xcp.read("tet_max_ns")
        overruns = xcp.read("overruns")
    steps = res.column("step_counter")
    assert len(steps) > 0
    gaps = [b - a for a, b in itertools.pairwise(steps) if b - a != 1]
    assert gaps == [], f"{len(gaps)} gaps in {len(steps)} samples ({dropped} DTOs dropped)"
    assert dropped == 0
    ts = res.timestamps_ns
    assert all(b > a for a, b in itertools.pairwise(ts))  # timestamps move forward
    print(
        f"DAQ ({slave.mode}): {len(steps)} samples x {len(names)} signals, 0 lost;"
        f" TET max {tet_max:.0f} ns, {overruns:.0f} periods skipped"
    )


def test_tet_with_and_without_a_daq_stream(any_slave: Slave, built: Built) -> None:
    slave = any_slave
    """Measured, not asserted (shared VM): the mean step time with and without DAQ."""
    model = built.manifest["blocks"]["model"]
    names = [
        "step_counter",
        *(s["name"] for k in ("inputs", "outputs", "states") for s in model[k]),
    ]

    def mean_tet(xcp: XcpClient, run: Callable[[], object]) -> tuple[float, float]:
        s0, e0, n0 = (xcp.read(n) for n in ("tet_sum_ns", "event_sum_ns", "step_counter"))
        run()
        s1, e1, n1 = (xcp.read(n) for n in ("tet_sum_ns", "event_sum_ns", "step_counter"))
        assert n1 > n0
        return (s1 - s0) / (n1 - n0), (e1 - e0) / (n1 - n0)

    with slave.client() as xcp:
        idle, _ = mean_tet(xcp, lambda: time.sleep(1.0))
        daq, event = mean_tet(xcp, lambda: xcp.daq(names, seconds=1.0))
        clock = [xcp.master.getDaqClock().timestamp for _ in range(2)]
    assert clock[1] >= clock[0]  # GET_DAQ_CLOCK counts microseconds forward
    print(
        f"TET mean ({slave.mode}): {idle:.0f} ns without DAQ, {daq:.0f} ns with"
        f" {len(names)} signals at 1 kHz ({event:.0f} ns of it in xcp_event)"
    )


# ---- robustness -------------------------------------------------------------------------------


def _raw(sock: socket.socket, packet: bytes) -> bytes | None:
    sock.send(struct.pack("<HH", len(packet), 0) + packet)
    try:
        data = sock.recv(2048)
    except TimeoutError:
        return None
    (length,) = struct.unpack("<H", data[:2])
    return data[4 : 4 + length]


def test_malformed_packets_are_counted_and_ignored(slave: Slave) -> None:
    a2l = A2l.load(slave.a2l_path)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.settimeout(2.0)
        sock.connect((a2l.host, a2l.port))
        assert (_raw(sock, b"\xff\x00") or b"")[:1] == b"\xff"  # CONNECT
        for bad in (b"\x01", b"\x00\x00\x00\x00", b"\x40\x00\x00\x00\xfd", b"\xff" * 3):
            sock.send(bad)
        assert _raw(sock, b"\x42") == b"\xfe\x20"  # unknown command: ERR_CMD_UNKNOWN
        assert _raw(sock, b"\xf6\x00") == b"\xfe\x21"  # short SET_MTA: ERR_CMD_SYNTAX
        sig = a2l["xcp.rx_malformed"]
        res = _raw(sock, bytes([0xF4, 4, 0, 0]) + struct.pack("<I", sig.address))
        assert res is not None and res[0] == 0xFF
        assert struct.unpack("<I", res[1:5])[0] == 4
        status = _raw(sock, b"\xfd")
        assert status is not None and status[0] == 0xFF  # still serving
        assert _raw(sock, b"\xfe") == b"\xff"  # DISCONNECT
    # and a normal master works afterwards
    with slave.client() as xcp:
        assert xcp.read("xcp.cmd_unknown") == 1
        assert xcp.read("xcp.cmd_syntax") == 1


def test_foreign_packets_do_not_disturb_the_connected_master(slave: Slave) -> None:
    a2l = A2l.load(slave.a2l_path)
    with slave.client() as xcp, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as other:
        other.sendto(struct.pack("<HH", 2, 0) + b"\xff\x00", (a2l.host, a2l.port))
        other.sendto(b"\x00\x01\x02", (a2l.host, a2l.port))
        assert xcp.read("balance_mx_raw") == 1000.0
        assert xcp.read("xcp.rx_foreign") == 2


def test_heartbeat_loss_sets_the_flag_and_a_silent_keyed_session_is_kept(
        built: Built, tmp_path: Path) -> None:
    slave = Slave(built, tmp_path, link_timeout_ms=200)
    try:
        xcp = slave.client(supervise=False)  # heartbeats by hand: then they stop (a crash)
        with xcp:
            xcp.unlock()
            xcp.heartbeat()
            xcp.write("cmd.arm_request", 1.0)
            line = slave.wait_for("LINK_LOST")  # the master goes quiet
            assert int(line.split("=")[1]) > 0
            assert xcp.read("armed") == 0  # armed only while supervised
            assert xcp.read("xcp.link_losses") == 1
            xcp.heartbeat()  # silent, not gone: the session is still there, keyed
            # a plain CONNECT from elsewhere is ignored; an unkeyed client cannot take over
            with pytest.raises(XcpTimeoutError), slave.client(secret=b"", timeout_s=0.5):
                pass
        with slave.client(preempt="never", timeout_s=0.5) as again:
            # the authenticated DISCONNECT of close() ended it: a new session, locked
            assert again.calibration_locked()
            assert again.read("link_faults") == 2  # the stale heartbeat, then the DISCONNECT
            assert again.read("armed") == 0  # a lost host link disarmed the target
            assert again.read("cmd.arm_request") == 0.0
    finally:
        slave.stop()


# ---- authenticated commands (docs/xcp.md) -----------------------------------------------------

ERR_ACCESS_DENIED, ERR_ACCESS_LOCKED, ERR_BACKOFF = 0x24, 0x25, 0x33


def _spoof(src_port: int, dst_port: int, payload: bytes) -> None:
    """One UDP datagram 127.0.0.1:src_port → 127.0.0.1:dst_port from a raw socket: the
    forger uses the connected master's own address and port (root only)."""
    from sewt.host.flood import send_spoofed

    send_spoofed(src_port, dst_port, payload)


def _frame(*packets: bytes) -> bytes:
    return b"".join(struct.pack("<HH", len(p), 0) + p for p in packets)


def _auth_download(key: bytes, counter: int, addr: int, data: bytes, tag: bytes | None = None
                   ) -> bytes:
    from sewt.host.xcp_client import auth_tag

    head = bytes([0xF1, 0x01, len(data), 0]) + struct.pack("<II", counter, addr) + data
    return head + (auth_tag(key, head) if tag is None else tag)


def _wait_value(xcp: XcpClient, name: str, want: float, timeout_s: float = 10.0) -> float:
    end = time.monotonic() + timeout_s  # a guard only: the next step applies a write
    v = xcp.read(name)
    while v != want and time.monotonic() < end:
        v = xcp.read(name)
    return v


@pytest.mark.skipif(not hasattr(socket, "SOCK_RAW"), reason="raw sockets")
def test_forged_writes_in_an_unlocked_session_are_refused(slave: Slave) -> None:
    """The issue's attack: a keyed host is connected and unlocked; packets with its source
    address and port try to arm: a plain DOWNLOAD, the authenticated form with a wrong tag,
    and a valid packet replayed (a stale counter). All refused, nothing armed; the host's
    own authenticated write still works."""
    with slave.client() as xcp:
        xcp.unlock()
        port = xcp.master.transport.sock.getsockname()[1]
        addr = xcp.a2l["cmd.arm_request"].address
        one = struct.pack("<d", 1.0)
        key = xcp._session_key
        assert key is not None
        before = {n: xcp.read(f"xcp.{n}") for n in ("plain_writes_refused", "auth_rejected")}
        set_mta = b"\xf6\x00\x00\x00" + struct.pack("<I", addr)
        forged = [
            _frame(set_mta, b"\xf0\x08" + one),  # plain SET_MTA + DOWNLOAD
            _frame(b"\xed\x08\x00\x00" + struct.pack("<I", addr) + one),  # SHORT_DOWNLOAD
            _frame(_auth_download(key[::-1], 10**6, addr, one)),  # a tag from a wrong key
            _frame(_auth_download(key, 10**6, addr, one, tag=bytes(16))),  # no valid tag
            _frame(_auth_download(key, 1, addr, one)),  # a valid tag, counter already used
        ]
        for datagram in forged:
            _spoof(port, slave.port, datagram)
        # the refusals (ERR packets) come to the host's socket too, untagged: a keyed read
        # (AUTH_UPLOAD) takes only its own tagged answer, so no read fails or lies
        want = (before["plain_writes_refused"] + 2, before["auth_rejected"] + 3)
        got = (-1.0, -1.0)
        end = time.monotonic() + 10.0  # a guard only: the target counts as it handles them
        while got != want and time.monotonic() < end:
            got = (xcp.read("xcp.plain_writes_refused"), xcp.read("xcp.auth_rejected"))
        assert got == want
        assert xcp.read("armed") == 0 and xcp.read("cmd.arm_request") == 0.0
        xcp.write("cmd.stick_roll_rate_rad_s", 0.125)  # after them: the host's own write
        assert _wait_value(xcp, "stick_roll_rate_rad_s", 0.125) == 0.125


@pytest.mark.skipif(not hasattr(socket, "SOCK_RAW"), reason="raw sockets")
def test_answers_forged_in_the_hosts_name_are_never_taken_for_its_reads(slave: Slave) -> None:
    """A forger on the keyed host's address and port sends a plain SHORT_UPLOAD of another
    signal, and a badly tagged command, just before each of the host's reads: the target
    answers both to the host's socket. The host takes only the answer tagged for its own
    read (the XCP-on-UDP CTR is no echo; before the tag, pyxcp paired the first answer to
    arrive, and a read returned the forger's value)."""
    with slave.client() as xcp:
        xcp.unlock()
        port = xcp.master.transport.sock.getsockname()[1]
        xcp.write("cmd.stick_roll_rate_rad_s", 0.125)
        assert _wait_value(xcp, "cmd.stick_roll_rate_rad_s", 0.125) == 0.125
        other = xcp.a2l["cmd.arm_request"].address  # 0.0: a forged answer shows at once
        upload = b"\xf4\x08\x00\x00" + struct.pack("<I", other)
        bad_tag = _auth_download(bytes(32), 10**6, other, struct.pack("<d", 1.0))
        reads = []
        for _ in range(200):
            _spoof(port, slave.port, _frame(upload))
            _spoof(port, slave.port, _frame(bad_tag))
            reads.append(xcp.read("cmd.stick_roll_rate_rad_s"))
        assert reads == [0.125] * 200
        assert xcp.foreign_answers > 0  # the forged answers did reach the host's reads
        assert xcp.read("armed") == 0


@pytest.mark.skipif(not hasattr(socket, "SOCK_RAW"), reason="raw sockets")
def test_a_datagram_packed_with_forged_tags_buys_two_hmac_checks(slave: Slave) -> None:
    """Each tag costs the target an HMAC (≈ 2 µs here): a forger in the keyed host's name
    packing one datagram with 40 badly tagged heartbeats gets 2 checked, the rest of the
    datagram dropped and counted, so 8 such datagrams a step cost 16 checks, not 320."""
    with slave.client() as xcp:
        xcp.unlock()
        port = xcp.master.transport.sock.getsockname()[1]
        names = ("xcp.auth_rejected", "xcp.auth_cmds_dropped")
        before = {n: xcp.read(n) for n in names}
        beat = bytes([0xF1, 0x02, 0, 0]) + struct.pack("<I", 10**6) + bytes(16)
        _spoof(port, slave.port, _frame(*[beat] * 40))
        want = {names[0]: before[names[0]] + 2, names[1]: before[names[1]] + 1}
        end = time.monotonic() + 10.0  # a guard only: the target counts as it handles them
        got = before
        while got != want and time.monotonic() < end:
            got = {n: xcp.read(n) for n in names}
        assert got == want
        xcp.write("cmd.stick_roll_rate_rad_s", 0.25)  # the host's own commands still pass
        assert _wait_value(xcp, "stick_roll_rate_rad_s", 0.25) == 0.25


def test_a_forged_disconnect_does_not_end_a_keyed_session(slave: Slave) -> None:
    with slave.client() as xcp:
        xcp.unlock()
        with pytest.raises(XcpTargetError, match="ACCESS_LOCKED"):
            xcp._call("DISCONNECT", xcp.master.disconnect)  # plain: refused, session kept
        xcp.write("cmd.arm_request", 1.0)
        assert _wait_value(xcp, "armed", 1) == 1  # still keyed and supervised
        assert xcp.read("xcp.disconnects_refused") == 1


def test_disarm_is_taken_from_any_source(slave: Slave) -> None:
    from sewt.host.xcp_client import hello, send_disarm

    a2l = A2l.load(slave.a2l_path)
    with slave.client() as host:
        host.unlock()
        host.write("cmd.arm_request", 1.0)
        assert _wait_value(host, "armed", 1) == 1
        # from a socket that never connected and has no key, while the host is connected
        assert send_disarm(a2l.host, a2l.port)
        assert _wait_value(host, "cmd.arm_request", 0.0) == 0.0
        assert host.read("armed") == 0
        assert host.read("xcp.disarms") == 1
        assert host.read("xcp.disarm_source_port") not in (0, slave.port)
        info = hello(a2l.host, a2l.port)
        assert info is not None and info.keyed and info.connected


def test_a_keyed_master_preempts_an_unkeyed_squatter(slave: Slave) -> None:
    a2l = A2l.load(slave.a2l_path)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as squatter:
        squatter.settimeout(2.0)
        squatter.sendto(_frame(b"\xff\x00"), (a2l.host, a2l.port))
        assert squatter.recv(64)[4] == 0xFF
        with pytest.raises(XcpTimeoutError):  # without the key: no answer, no take-over
            with slave.client(secret=b"wrong" * 4, timeout_s=0.5):
                pass
        with slave.client(timeout_s=1.0) as keyed:
            keyed.unlock()
            assert keyed.read("xcp.preemptions") == 1
            assert squatter.recv(64)[4:6] == b"\xfd\x07"  # told: EV_SESSION_TERMINATED
            squatter.sendto(_frame(b"\xff\x00"), (a2l.host, a2l.port))  # tries to come back
            keyed.write("cmd.arm_request", 1.0)
            assert _wait_value(keyed, "armed", 1) == 1


def test_brute_force_is_slowed_down_and_counted(slave: Slave) -> None:
    """Wrong keys one by one: after XCP_UNLOCK_FREE_FAILURES the target answers GET_SEED
    with ERR_RESOURCE_TEMPORARY_NOT_ACCESSIBLE until the back-off has passed; packed
    GET_SEEDs get one answer per datagram."""
    a2l = A2l.load(slave.a2l_path)
    answers: list[int] = []
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as m:
        m.settimeout(2.0)
        for _ in range(12):  # as fast as the target answers
            m.sendto(_frame(b"\xff\x00"), (a2l.host, a2l.port))
            m.recv(64)
            m.sendto(_frame(b"\xf8\x00\x01", b"\xf8\x00\x01", b"\xf8\x00\x01"),
                     (a2l.host, a2l.port))
            seed = m.recv(64)
            answers.append(seed[4] if seed[4] == 0xFE and seed[5] == ERR_BACKOFF else 0xFF)
            if seed[4] == 0xFF:
                m.sendto(_frame(b"\xf7\x20" + bytes(32)), (a2l.host, a2l.port))
                assert m.recv(64)[5] == ERR_ACCESS_LOCKED
                assert m.recv(64)[4:6] == b"\xfd\x07"  # EV_SESSION_TERMINATED
            else:
                m.sendto(_frame(b"\xfe"), (a2l.host, a2l.port))
                m.recv(64)
            m.settimeout(0.05)
            with pytest.raises(TimeoutError):  # one answer per datagram: the rest dropped
                m.recv(64)
            m.settimeout(2.0)
    with slave.client() as xcp:
        failures = xcp.read("xcp.unlock_failures")
        backoffs = xcp.read("xcp.unlock_backoffs")
        dropped = xcp.read("xcp.key_cmds_dropped")
    assert answers[:3] == [0xFF] * 3  # the free attempts
    assert backoffs >= 1 and 0xFE in answers  # then the back-off refuses seeds
    assert failures == answers.count(0xFF) and failures < 12
    assert dropped == 12  # counted once per datagram: the rest of it is dropped


def test_a_switch_takes_exactly_0_or_1(slave: Slave) -> None:
    with slave.client() as xcp:
        xcp.unlock()
        with pytest.raises(XcpTargetError, match="OUT_OF_RANGE"):
            xcp.write("cmd.arm_request", 0.5)  # inside [0, 1], but no switch position
        assert xcp.read("cmd.arm_request") == 0.0


def test_command_line_reads_and_writes(
    slave: Slave, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from sewt.host.xcp_client import main

    key = tmp_path / "host.key"
    key.write_text(slave.secret.hex())
    assert main([str(slave.a2l_path), "read", "mx_wt_nm"]) == 0
    assert capsys.readouterr().out.strip() == "mx_wt_nm = 5.0 N*m"
    assert main([str(slave.a2l_path), "--key", str(key), "write", "zeta", "0.9"]) == 0
    assert capsys.readouterr().out.strip() == "zeta = 0.9"
    assert main([str(slave.a2l_path), "--key", str(key), "write", "zeta", "9"]) == 1
    assert "outside" in capsys.readouterr().out


@pytest.mark.slow
def test_every_measurement_for_60_s_loses_no_sample(built: Built, tmp_path: Path) -> None:
    """The issue's acceptance run: every measurement of the A2L at 1 kHz for 60 s through
    the deferred sender, as the runtime sends."""
    slave = Slave(built, tmp_path, tx_thread=True)
    try:
        a2l = A2l.load(slave.a2l_path)
        names = [n for n, s in a2l.signals.items() if s.kind == "MEASUREMENT"]
        with slave.client() as xcp:
            res = xcp.daq(names, seconds=60.0)
            dropped = xcp.read("xcp.dto_dropped")
            overruns = xcp.read("overruns")
    finally:
        slave.stop()
    steps = res.column("step_counter")
    gaps = [b - a for a, b in itertools.pairwise(steps) if b - a != 1]
    assert len(steps) > 0 and gaps == [], f"{len(gaps)} gaps in {len(steps)} samples"
    assert dropped == 0
    print(f"60 s: {len(steps)} samples x {len(names)} signals, 0 lost, {overruns:.0f} skipped")
