"""sewt-target as a real process, in lockstep: DAQ frames through python-can (sewt-udp),
operator commands over its UDP command port, pulse widths read back from a temporary sysfs
tree. Every fault is injected from outside and must put the flaps at neutral in the very
step it is seen, and stay latched until acknowledged."""

from __future__ import annotations

import json
import os
import re
import socket
import struct
import subprocess
from collections.abc import Iterator
from pathlib import Path

import can
import pytest

from sewt.codegen.build_target import build_target
from sewt.codegen.config import Config
from sewt.codegen.interfaces import CanDaq, build_interfaces
from sewt.codegen.interfaces.can_daq import timeout_steps
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import Layout, ensure_built
from sewt.host.target_lockstep import (
    StepResult,
    TargetProcess,
    daq_frames,
    free_udp_port,
    make_sysfs_tree,
    parse_pwm_datagram,
    read_pulses,
)
from sewt.paths import TARGET_C

NEUTRAL = [760000] * 4
STICK = 0.2617993877991494  # full stick, 15 deg/s
CHANNELS = ["balance_mx", "acc1", "acc2", "acc3", "acc4"]


@pytest.fixture(scope="module")
def target_exe(default_lib: ModelLibrary, default_layout: Layout) -> Path:
    return build_target(default_layout.gen, default_layout.root, "cc")


@pytest.fixture(scope="module")
def narrow_exe(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A build whose acc1 channel only accepts raw counts in ±20000."""
    cfg = Config.model_validate({"daq": {"acc1": {"scale": 0.005, "raw_min": -20000,
                                                  "raw_max": 20000}}})
    layout = Layout(tmp_path_factory.mktemp("narrow"))
    ensure_built(cfg, layout)
    return build_target(layout.gen, layout.root, "cc")


@pytest.fixture
def daq() -> CanDaq:
    return build_interfaces(Config()).can


def frames(daq: CanDaq, **raw: int) -> list[can.Message]:
    return daq_frames(daq, {ch: raw.get(ch, 0) for ch in CHANNELS})


def start(exe: Path, tmp: Path, *extra: str) -> TargetProcess:
    root = make_sysfs_tree(tmp / "pwm")
    return TargetProcess(exe, f"sysfs:{root}", lockstep=True, extra_args=list(extra))


def step(t: TargetProcess, daq: CanDaq, send: bool = True, **raw: int) -> StepResult:
    if send:
        t.send_frames(frames(daq, **raw))
    return t.tick()


def make_active(t: TargetProcess, daq: CanDaq, max_steps: int = 3000) -> StepResult:
    """Arm with the controller on and full stick, until the flaps have left neutral (the
    engaged controller fades in from neutral: how long that takes is the design's)."""
    t.set_operator(STICK, 1.0, 1.0)
    t.send_frames(frames(daq))
    t.command("arm")
    r = t.tick()
    assert r.state == "ACTIVE", t.status()
    for _ in range(max_steps):
        r = step(t, daq, balance_mx=300)
        if r.pulse_ns != NEUTRAL:
            break
    assert r.state == "ACTIVE" and r.pulse_ns != NEUTRAL
    return r


@pytest.fixture
def active(target_exe: Path, tmp_path: Path, daq: CanDaq) -> Iterator[TargetProcess]:
    with start(target_exe, tmp_path) as t:
        make_active(t, daq)
        yield t


def assert_faulted_neutral(t: TargetProcess, r: StepResult, cause: str) -> None:
    assert r.state == "FAULT", r
    assert r.pulse_ns == NEUTRAL and r.flap_rad == [0.0] * 4
    st = t.status()
    assert cause in st["faults"].split("|"), st
    assert read_pulses(Path(t.pwm.removeprefix("sysfs:"))) == NEUTRAL


def assert_latched_until_ack(t: TargetProcess, daq: CanDaq) -> None:
    """Cause gone (healthy inputs again): still FAULT, until ack; then DISARMED, re-armable."""
    t.set_operator(0.0, 1.0, 1.0)
    for _ in range(3):
        r = step(t, daq)
        assert r.state == "FAULT" and r.pulse_ns == NEUTRAL
    t.command("ack")
    r = step(t, daq)
    assert r.state == "DISARMED" and r.pulse_ns == NEUTRAL
    t.command("arm")
    assert step(t, daq).state == "ACTIVE"


# ------------------------------------------------------------------------- start, arm


def test_help_documents_every_option(target_exe: Path) -> None:
    out = subprocess.run([str(target_exe), "--help"], capture_output=True, text=True,
                         check=True).stdout
    parsed = set(re.findall(r'strcmp\(a, "(--[a-z0-9-]+)"\)', (TARGET_C / "main.c").read_text()))
    assert len(parsed) >= 12
    for option in parsed:
        assert re.search(rf"^\s+{re.escape(option)}\b", out, re.M), f"{option} not in --help"
    res = subprocess.run([str(target_exe), "--bogus"], capture_output=True, text=True)
    assert res.returncode == 2 and "--bogus" in res.stderr


def test_ports_are_never_handed_out_twice_nor_from_the_ephemeral_range() -> None:
    low = int(Path("/proc/sys/net/ipv4/ip_local_port_range").read_text().split()[0])
    ports = [free_udp_port() for _ in range(300)]
    assert len(set(ports)) == len(ports)
    assert max(ports) < low


def test_a_port_in_use_is_a_start_error_not_a_timeout(target_exe: Path, tmp_path: Path) -> None:
    # "Address already in use" holds the word "ready": it once passed for the ready line
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", 0))
        t = TargetProcess(target_exe, f"sysfs:{make_sysfs_tree(tmp_path / 'pwm')}",
                          cmd_port=taken.getsockname()[1])
        with pytest.raises(RuntimeError, match=r"did not start: .*Address already in use"):
            t.start()


def test_a_pwm_root_too_long_for_its_paths_is_refused_by_name(target_exe: Path,
                                                              tmp_path: Path) -> None:
    """`--pwm sysfs:ROOT` with ROOT 500 characters: the channel paths do not fit the HAL's
    512-byte buffers. Refused as too long, never opened cut (a cut path can name another
    file: before, the export was written to the cut path and the error was 'No such file')."""
    pad = 500 - len(str(tmp_path)) - 2
    root = make_sysfs_tree(tmp_path / ("p" * (pad // 2)) / ("q" * (pad - pad // 2)))
    assert len(str(root)) == 500 and (root / "pwmchip0" / "pwm0").is_dir()
    t = TargetProcess(target_exe, f"sysfs:{root}")
    with pytest.raises(RuntimeError, match=r"did not start: .*File name too long"):
        t.start()


def test_starts_disarmed_with_period_before_neutral_duty(target_exe: Path, tmp_path: Path,
                                                         daq: CanDaq) -> None:
    with start(target_exe, tmp_path) as t:
        ch = tmp_path / "pwm" / "pwmchip0" / "pwm2"
        assert (ch / "period").read_text() == "1785714\n"
        assert (ch / "duty_cycle").read_text() == "760000\n"
        assert (ch / "enable").read_text() == "1\n"
        r = step(t, daq)
        assert (r.state, r.pulse_ns, r.step) == ("DISARMED", NEUTRAL, 0)
        t.set_operator(STICK, 1.0, 1.0)  # controller on, but not armed: still neutral
        for _ in range(20):
            assert step(t, daq, balance_mx=500).pulse_ns == NEUTRAL
    assert "TET [us]" in t.output and "steps" in t.output
    assert read_pulses(tmp_path / "pwm") == NEUTRAL


def test_arm_needs_fresh_daq(target_exe: Path, tmp_path: Path, daq: CanDaq) -> None:
    with start(target_exe, tmp_path) as t:
        t.command("arm")
        assert step(t, daq, send=False).state == "DISARMED"
        st = t.status()
        assert st["reject"] == "DAQ_not_fresh" and st["arm_rejects"] == "1"
        # only one of the two messages arrives: still refused
        t.send_frames(frames(daq)[:1])
        t.command("arm")
        assert t.tick().state == "DISARMED" and t.status()["arm_rejects"] == "2"
        t.command("arm")
        assert step(t, daq).state == "ARMED"  # controller off: armed, holding neutral


def test_arm_needs_parameters_matching_the_manifest(target_exe: Path, tmp_path: Path,
                                                     daq: CanDaq, default_layout: Layout) -> None:
    manifest = json.loads((default_layout.gen / "manifest.json").read_text())
    with start(target_exe, tmp_path, "--params-sha256", "0" * 64) as t:
        t.command("arm")
        assert step(t, daq).state == "DISARMED"
        st = t.status()
        assert st["reject"] == "parameters_differ_from_the_manifest"
        assert st["params_match"] == "0"
    with start(target_exe, tmp_path, "--params-sha256", manifest["params_sha256"]) as t:
        assert t.status()["params_match"] == "1"  # computed from the live parameters in C
        t.command("arm")
        assert step(t, daq).state == "ARMED"


def test_active_follows_model_and_disarm_is_neutral_in_one_step(active: TargetProcess,
                                                                daq: CanDaq) -> None:
    r = step(active, daq, balance_mx=300)
    assert r.state == "ACTIVE" and r.pulse_ns != NEUTRAL
    assert read_pulses(Path(active.pwm.removeprefix("sysfs:"))) == r.pulse_ns
    active.command("disarm")
    r = step(active, daq, balance_mx=300)
    assert (r.state, r.pulse_ns, r.flap_rad) == ("DISARMED", NEUTRAL, [0.0] * 4)
    assert read_pulses(Path(active.pwm.removeprefix("sysfs:"))) == NEUTRAL


def test_flap_limits_hold_whatever_the_controller(active: TargetProcess, daq: CanDaq) -> None:
    limit = 15 * 3.141592653589793 / 180
    slew = 500 * 3.141592653589793 / 180 * 1e-3
    prev = None
    for k in range(400):  # full stick and a large measured moment: the flaps work hard
        r = step(active, daq, balance_mx=20000 if k % 50 < 25 else -20000)
        assert all(abs(f) <= limit for f in r.flap_rad)
        if prev is not None:
            assert all(abs(a - b) <= slew * (1 + 1e-12) for a, b in zip(r.flap_rad, prev,
                                                                      strict=True))
        prev = r.flap_rad


# ------------------------------------------------------------------------- faults


def test_daq_timeout_faults_exactly_after_the_timeout(active: TargetProcess, daq: CanDaq) -> None:
    n = timeout_steps(daq.messages[0], 1e-3)
    for _ in range(n - 1):  # frames stop: held means, still fresh
        assert step(active, daq, send=False).state == "ACTIVE"
    r = step(active, daq, send=False)
    assert_faulted_neutral(active, r, "DAQ_TIMEOUT")
    assert_latched_until_ack(active, daq)


def test_one_stale_message_is_enough(active: TargetProcess, daq: CanDaq) -> None:
    n = timeout_steps(daq.messages[1], 1e-3)
    r = None
    for _ in range(n):
        active.send_frames(frames(daq)[:1])  # balance keeps coming, accelerations stop
        r = active.tick()
    assert r is not None
    assert_faulted_neutral(active, r, "DAQ_TIMEOUT")


@pytest.mark.parametrize("command, cause", [
    ("stick nan", "NONFINITE"),
    ("stick inf", "NONFINITE"),
    ("stick -inf", "NONFINITE"),
    ("stick 10", "OUT_OF_RANGE"),
    ("ctrl 0.5", "OUT_OF_RANGE"),
    ("gla 2", "OUT_OF_RANGE"),
])
def test_bad_operator_input_faults_in_the_same_step(active: TargetProcess, daq: CanDaq,
                                                    command: str, cause: str) -> None:
    active.command(command)
    r = step(active, daq)
    assert_faulted_neutral(active, r, cause)
    active.command("ack")  # cause still present: refused, still FAULT
    r = step(active, daq)
    assert r.state == "FAULT" and active.status()["reject"] == "fault_cause_still_present"
    assert_latched_until_ack(active, daq)


def test_daq_sample_out_of_range_faults(narrow_exe: Path, tmp_path: Path, daq: CanDaq) -> None:
    with start(narrow_exe, tmp_path) as t:
        make_active(t, daq)
        assert step(t, daq, acc1=20000).state == "ACTIVE"  # at the limit: fine
        # one bad sample among several in a step is enough, even if the mean is in range
        t.send_frames(frames(daq, acc1=20001) + frames(daq, acc1=0))
        r = t.tick()
        assert_faulted_neutral(t, r, "OUT_OF_RANGE")
        assert t.status()["out_of_range"] == "1"
        assert_latched_until_ack(t, daq)


def test_pwm_write_error_faults_and_stays(target_exe: Path, tmp_path: Path, daq: CanDaq) -> None:
    root = make_sysfs_tree(tmp_path / "pwm")
    fifo = root / "pwmchip0" / "pwm0" / "duty_cycle"
    fifo.unlink()
    os.mkfifo(fifo)
    reader = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)  # the "driver" at the other end
    try:
        with TargetProcess(target_exe, f"sysfs:{root}", lockstep=True) as t:
            make_active(t, daq)  # the flaps fade in from neutral
            os.close(reader)  # the channel goes away under the running target
            reader = -1
            for _ in range(50):  # its next write: on a change, or the 10 ms re-write
                r = step(t, daq, balance_mx=300)
                if r.state != "ACTIVE":
                    break
            assert r.state == "FAULT" and r.pulse_ns == NEUTRAL
            st = t.status()
            assert "PWM_WRITE" in st["faults"] and int(st["pwm_errors"]) >= 1
            for i in (1, 2, 3):  # the channels that still work are at neutral
                assert (root / "pwmchip0" / f"pwm{i}" / "duty_cycle").read_text() == "760000\n"
            t.command("ack")  # the channel is still broken: refused
            assert step(t, daq).state == "FAULT"
            assert t.status()["reject"] == "fault_cause_still_present"
    finally:
        if reader >= 0:
            os.close(reader)


def test_malformed_frames_are_counted_and_ignored(active: TargetProcess, daq: CanDaq) -> None:
    bal, acc = daq.messages
    header = struct.Struct(">BBBH")
    active.send_frames([can.Message(arbitration_id=acc.frame_id, data=bytes(7),
                                    is_extended_id=False)])  # wrong DLC
    active.send_frames([can.Message(arbitration_id=0x555, data=bytes(8),
                                    is_extended_id=False)])  # unknown id
    active.send_frames([can.Message(arbitration_id=bal.frame_id, data=bytes(2),
                                    is_extended_id=True)])  # right number, extended: unknown
    active.send_raw(b"\x02\x00")  # shorter than the header
    active.send_raw(header.pack(3, 0, 0, 1) + struct.pack(">IB", bal.frame_id, 2) + bytes(2))
    active.send_raw(header.pack(2, 0, 0, 2) + struct.pack(">IB", bal.frame_id, 2) + bytes(2))
    active.send_raw(bytes(range(256)) * 4)  # noise
    r = step(active, daq, balance_mx=300)
    assert r.state == "ACTIVE"
    st = active.status()
    assert (st["bad_dlc"], st["unknown_id"], st["short_datagrams"]) == ("1", "2", "1")
    assert int(st["bad_headers"]) == 1 + 1 and st["truncated"] == "1"  # noise: version 0
    assert active.ask("hello target") == "error: unknown command"
    assert active.ask("status").startswith("state=ACTIVE")
    assert active.status()["cmd_bad"] == "1"


def test_socketcan_open_failure_is_one_clean_line(target_exe: Path, tmp_path: Path) -> None:
    root = make_sysfs_tree(tmp_path / "pwm")
    res = subprocess.run([str(target_exe), "--can", "socketcan:nonexistent0", "--pwm",
                          f"sysfs:{root}", "--cmd", f"127.0.0.1:{free_udp_port()}"],
                         capture_output=True, text=True, timeout=10)
    assert res.returncode == 1
    assert res.stderr.startswith("sewt-target: socketcan:nonexistent0:")
    assert res.stderr.count("\n") == 1
    assert read_pulses(root) == NEUTRAL  # PWM opened first: neutral even on a failed start


def test_udp_pwm_output(target_exe: Path, daq: CanDaq) -> None:
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sink:
        sink.bind(("127.0.0.1", 0))
        sink.settimeout(5)
        port = sink.getsockname()[1]
        with TargetProcess(target_exe, f"udp:127.0.0.1:{port}", lockstep=True) as t:
            first = sink.recv(64)  # neutral at open
            step(t, daq)
            second = sink.recv(64)
        for msg in (first, second):
            magic, _seq, period, *duty = struct.unpack(">7I", msg)
            assert (magic, period, duty) == (0x53505731, 1785714, NEUTRAL)
            d = parse_pwm_datagram(msg)
            assert (d.period_ns, list(d.duty_ns)) == (1785714, NEUTRAL)
        assert parse_pwm_datagram(second).step == parse_pwm_datagram(first).step + 1
