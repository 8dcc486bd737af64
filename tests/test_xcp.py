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

import pytest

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

    def client(self, secret: bytes | None = None) -> XcpClient:
        """A pyxcp master configured from nothing but the A2L (and the key file)."""
        return XcpClient(A2l.load(self.a2l_path), self.secret if secret is None else secret)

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


def test_link_loss_sets_the_flag_after_the_timeout(built: Built, tmp_path: Path) -> None:
    slave = Slave(built, tmp_path, link_timeout_ms=200)
    try:
        xcp = slave.client()
        with xcp:
            xcp.unlock()
            xcp.write("cmd.arm_request", 1.0)
            line = slave.wait_for("LINK_LOST")  # the master goes quiet
        assert int(line.split("=")[1]) > 0
        with slave.client() as again:  # a new CONNECT clears the latch, the fault stays counted
            assert again.read("link_faults") == 1
            assert again.read("xcp.link_losses") == 1
            assert again.calibration_locked()  # the lost session's unlock did not survive
            assert again.read("armed") == 0  # a lost host link disarmed the target
            assert again.read("cmd.arm_request") == 0.0
    finally:
        slave.stop()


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
