"""sewt-target's host link options, and the HOST_LINK fault at step granularity (lockstep):
a master that connects and then goes silent while the target is ACTIVE puts the flaps at
neutral in the first step after the link timeout, latched."""

from __future__ import annotations

import socket
import struct
import subprocess
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import can
import pytest
from test_e2e_host import K_RATE

from sewt.codegen.build_target import build_target
from sewt.codegen.config import Config
from sewt.codegen.interfaces import build_interfaces
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import Layout
from sewt.host.target_lockstep import TargetProcess, daq_frames, free_udp_port, make_sysfs_tree
from sewt.host.xcp_client import A2l, XcpClient

T = TypeVar("T")

NEUTRAL = [760000] * 4
CHANNELS = ["balance_mx", "acc1", "acc2", "acc3", "acc4"]
CONNECT = struct.pack("<HHBB", 2, 0, 0xFF, 0x00)  # XCP on UDP: LEN, CTR, CONNECT mode 0


@pytest.fixture(scope="module")
def exe(default_lib: ModelLibrary, default_layout: Layout) -> Path:
    return build_target(default_layout.gen, default_layout.root, "cc")


def _frames() -> list[can.Message]:
    return daq_frames(build_interfaces(Config()).can, {ch: 0 for ch in CHANNELS})


def test_xcp_needs_a_key_and_a_readable_one(exe: Path, tmp_path: Path) -> None:
    # own ports: the defaults (CAN 20000, cmd 20001) may be taken by another target
    ports = ["--can", f"udp:127.0.0.1:{free_udp_port()}", "--cmd", f"127.0.0.1:{free_udp_port()}"]
    res = subprocess.run([str(exe), "--xcp", "0", "--pwm", "udp:127.0.0.1:9", *ports],
                         capture_output=True, text=True, timeout=10)
    assert res.returncode == 2 and "--xcp: needs --key FILE" in res.stderr
    bad = tmp_path / "bad.key"
    bad.write_text("not hex\n")
    res = subprocess.run([str(exe), "--xcp", "0", "--key", str(bad), "--pwm", "udp:127.0.0.1:9",
                          "--lockstep", *ports], capture_output=True, text=True, timeout=10)
    assert res.returncode == 1 and "expected a file of 32..128 hex digits" in res.stderr
    short = tmp_path / "short.key"
    short.write_text("ab" * 15 + "\n")  # 15 bytes: brute-forced in seconds
    res = subprocess.run([str(exe), "--xcp", "0", "--key", str(short), "--pwm",
                          "udp:127.0.0.1:9", "--lockstep", *ports], capture_output=True,
                         text=True, timeout=10)
    assert res.returncode == 1 and "at least 16 bytes" in res.stderr


def test_the_build_is_non_pie_with_an_a2l(exe: Path) -> None:
    from elftools.elf.elffile import ELFFile

    with exe.open("rb") as fh:
        assert ELFFile(fh).header["e_type"] == "ET_EXEC"
    a2l = (exe.parent / "sewt-target.a2l").read_text()
    for name in ("tm.step_counter", "cmd_arm_count", "k_rate_1_s", "xcp.dto_sent"):
        assert f" {name} " in a2l or f" {name}\n" in a2l, name


def _while_ticking(t: TargetProcess, fn: Callable[[], T]) -> T:
    """Run an XCP exchange while the lockstep target steps (its poll answers it)."""
    out: list[T] = []
    worker = threading.Thread(target=lambda: out.append(fn()))
    worker.start()
    while worker.is_alive():
        t.send_frames(_frames())
        t.tick()
    assert out, "the XCP exchange failed"
    return out[0]


def _client(exe: Path, port: int, secret: bytes) -> XcpClient:
    a2l = A2l.load(exe.parent / "sewt-target.a2l")
    a2l.port = port
    return XcpClient(a2l, secret, supervise=False)


def test_arming_needs_a_supervising_session_and_its_loss_is_host_link_in_that_step(
        exe: Path, tmp_path: Path) -> None:
    """Arming is refused without a supervising session (the text port's arm is allowed
    here, the supervision is still required); with one it arms; when its authenticated
    heartbeat goes stale (the host stops: a crash) the flaps are neutral in the first step
    after the link timeout, latched. A plain CONNECT from elsewhere changes nothing."""
    secret = bytes(range(32))
    key = tmp_path / "xcp.key"
    key.write_text(secret.hex())
    port = free_udp_port()
    pwm = make_sysfs_tree(tmp_path / "pwm")
    args = ["--xcp", f"127.0.0.1:{port}", "--key", str(key), "--link-timeout-ms", "50",
            "--allow-cmd-port-control"]
    with TargetProcess(exe, f"sysfs:{pwm}", lockstep=True, extra_args=args) as t, \
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as squatter:
        t.set_operator(0.2617993877991494, 1.0, 1.0)  # text port allowed explicitly
        t.send_frames(_frames())
        t.command("arm")
        r = t.tick()
        assert r.state == "DISARMED" and t.status()["reject"] == "host_link_lost"
        host = _client(exe, port, secret)
        _while_ticking(t, host.__enter__)
        _while_ticking(t, host.unlock)
        _while_ticking(t, host.heartbeat)
        t.command("arm")
        for _ in range(3000):  # the engaged controller fades in from neutral
            t.send_frames(_frames())
            r = t.tick()
            if r.state == "ACTIVE":
                _while_ticking(t, host.heartbeat)
            if r.pulse_ns != NEUTRAL:
                break
        assert r.state == "ACTIVE" and r.pulse_ns != NEUTRAL
        squatter.sendto(CONNECT, ("127.0.0.1", port))  # ignored: a master is connected
        time.sleep(0.3)  # no heartbeat for longer than the 50 ms link timeout
        t.send_frames(_frames())
        r = t.tick()
        assert r.state == "FAULT" and r.pulse_ns == NEUTRAL and r.flap_rad == [0.0] * 4
        st = t.status()
        assert st["faults"] == "HOST_LINK" and st["host_link_lost"] == "1"
        t.command("ack")  # refused: no supervising session
        t.send_frames(_frames())
        assert t.tick().state == "FAULT"
        _while_ticking(t, host.heartbeat)  # the host is back (the same keyed session)
        t.command("ack")
        t.send_frames(_frames())
        assert t.tick().state == "DISARMED"
        _while_ticking(t, host.close)


def test_without_allow_the_text_port_moves_nothing(exe: Path, tmp_path: Path) -> None:
    key = tmp_path / "xcp.key"
    key.write_text("ab" * 32)
    pwm = make_sysfs_tree(tmp_path / "pwm")
    args = ["--xcp", f"127.0.0.1:{free_udp_port()}", "--key", str(key)]
    with TargetProcess(exe, f"sysfs:{pwm}", lockstep=True, extra_args=args) as t:
        assert t.ask("arm").startswith("error: operator commands come over XCP")
        t.send_frames(_frames())
        assert t.tick().state == "DISARMED"
        assert t.status()["cmd_bad"] == "1"


def test_no_allocation_after_init_while_serving_xcp_and_daq(exe: Path, tmp_path: Path) -> None:
    """The LD_PRELOAD shim of test_target_noheap around a free-running target that serves a
    master: connect, unlock, writes committed, a DAQ stream of every measurement."""
    import os

    from test_target_noheap import SHIM

    from sewt.host.recording import measurements, record
    from sewt.host.xcp_client import A2l, XcpClient

    (tmp_path / "shim.c").write_text(SHIM)
    shim = tmp_path / "shim.so"
    res = subprocess.run(["cc", "-shared", "-fPIC", "-O2", str(tmp_path / "shim.c"), "-o",
                          str(shim), "-ldl"], capture_output=True, text=True)
    if res.returncode != 0:
        pytest.skip(f"cannot build the malloc-counting shim: {res.stderr.strip()[:200]}")
    key = tmp_path / "xcp.key"
    key.write_text("cd" * 32)
    port, cmd = free_udp_port(), free_udp_port()
    target = subprocess.Popen(
        [str(exe), "--xcp", f"127.0.0.1:{port}", "--key", str(key), "--no-rt", "--pwm",
         f"udp:127.0.0.1:{free_udp_port()}", "--can", f"udp:127.0.0.1:{free_udp_port()}",
         "--cmd", f"127.0.0.1:{cmd}", "--duration", "60"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "LD_PRELOAD": str(shim)})
    try:
        assert target.stdout is not None and "sewt-target: ready" in target.stdout.readline()
        a2l = A2l.load(exe.parent / "sewt-target.a2l")
        a2l.port = port
        with XcpClient(a2l, bytes.fromhex("cd" * 32)) as x:
            x.unlock()
            x.write("cmd_gla_enable", 1.0)
            x.write("k_rate_1_s", 3.5)
            rec = record(x, measurements(x), 1.0)
            x.write("k_rate_1_s", K_RATE)
            assert x.read("host_cmd.gla_enable") == 1.0
        assert rec.samples > 100 and rec.gaps() == (0, 0)
    finally:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            sock.sendto(b"quit", ("127.0.0.1", cmd))
        _, err = target.communicate(timeout=20)
    assert "allocations after ready: 0" in err, err[-500:]
