"""Faults and attacks injected into the real sewt-target in lockstep (issue 10): a sysfs PWM
channel that dies while its duty is constant, a forged DAQ feed from another sender, a
second interleaved DAQ stream, a model state outside its range at arming, `reset`, and an
`inject` that is not allowed."""

from __future__ import annotations

import socket
import struct
import subprocess
from pathlib import Path

import can
import pytest

from sewt.codegen.build_target import build_target
from sewt.codegen.config import Config
from sewt.codegen.interfaces import CanDaq, build_interfaces
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import Layout
from sewt.host.can_udp import encode_datagram
from sewt.host.target_lockstep import (
    StepResult,
    TargetProcess,
    daq_frames,
    free_udp_port,
    make_sysfs_tree,
)
from sewt.host.xcp_client import A2l

NEUTRAL = [760000] * 4
STICK = 0.2617993877991494
CHANNELS = ["balance_mx", "acc1", "acc2", "acc3", "acc4"]
REFRESH_STEPS = 2 * 4  # one channel every 2 steps, four channels: each every 8 steps


@pytest.fixture(scope="module")
def target_exe(default_lib: ModelLibrary, default_layout: Layout) -> Path:
    return build_target(default_layout.gen, default_layout.root, "cc")


@pytest.fixture
def daq() -> CanDaq:
    return build_interfaces(Config()).can


def frames(daq: CanDaq, **raw: int) -> list[can.Message]:
    return daq_frames(daq, {ch: raw.get(ch, 100) for ch in CHANNELS})


def step(t: TargetProcess, daq: CanDaq, **raw: int) -> StepResult:
    t.send_frames(frames(daq, **raw))
    return t.tick()


def active(t: TargetProcess, daq: CanDaq) -> StepResult:
    t.set_operator(STICK, 1.0, 1.0)
    step(t, daq)
    t.command("arm")
    for _ in range(3000):  # the engaged controller fades in from neutral
        r = step(t, daq)
        if r.pulse_ns != NEUTRAL:
            break
    assert r.state == "ACTIVE" and r.pulse_ns != NEUTRAL, r
    return r


def test_sysfs_channel_dying_at_constant_duty_is_a_fault_within_the_refresh(
        target_exe: Path, tmp_path: Path, daq: CanDaq) -> None:
    root = make_sysfs_tree(tmp_path / "pwm")
    with TargetProcess(target_exe, f"sysfs:{root}", lockstep=True) as t:
        active(t, daq)
        t.command("stick 0")
        t.command("ctrl 0")  # the model fades its flaps to zero: back to ARMED, constant duty
        for _ in range(2000):
            r = step(t, daq)
            if r.state == "ARMED":
                break
        t.command("ctrl 1")
        r = step(t, daq)
        assert r.state == "ACTIVE", r
        (root / "pwmchip0" / "pwm2" / "duty_cycle").unlink()  # the channel goes away
        steps = 0
        while r.state != "FAULT" and steps <= REFRESH_STEPS:
            r = step(t, daq)
            steps += 1
        assert r.state == "FAULT" and r.pulse_ns == NEUTRAL and steps <= REFRESH_STEPS, (steps, r)
        st = t.status()
        assert "PWM_WRITE" in st["faults"] and int(st["pwm_refresh_errors"]) >= 1, st


def test_arming_checks_every_pwm_channel_now(target_exe: Path, tmp_path: Path,
                                             daq: CanDaq) -> None:
    """The channel dies just before `arm`: the arming step itself reads every channel back."""
    root = make_sysfs_tree(tmp_path / "pwm")
    with TargetProcess(target_exe, f"sysfs:{root}", lockstep=True) as t:
        for _ in range(5):
            step(t, daq)
        dead = root / "pwmchip0" / "pwm3" / "duty_cycle"
        dead.unlink()
        dead.mkdir()  # not even writable by root
        t.command("arm")
        r = step(t, daq)
        assert r.state == "DISARMED" and r.pulse_ns == NEUTRAL, r
        assert t.status()["reject"] == "PWM_not_ready"


def feed_from_another_sender(t: TargetProcess, daq: CanDaq, steps: int,
                             **raw: int) -> StepResult:
    """`steps` lockstep periods fed from a new UDP source (a forger, or a restarted tunnel);
    the target's own feed sends only a sentinel after them, so each tick waits for the
    foreign frames to have arrived."""
    other = can.Bus(interface="sewt-udp", channel=f"127.0.0.1:{t.can_port}")
    sentinel = [can.Message(arbitration_id=0x555, data=bytes(8), is_extended_id=False)]
    try:
        for _ in range(steps):
            other.send_batch(frames(daq, **raw))
            t.send_frames(sentinel)
            r = t.tick()
    finally:
        other.shutdown()
    return r


def test_forged_daq_from_another_sender_is_dropped_and_the_real_feed_times_out(
        target_exe: Path, tmp_path: Path, daq: CanDaq) -> None:
    """The real feed pauses; an in-range feed from another port takes its place: dropped,
    counted, and the real feed's silence is DAQ_TIMEOUT (neutral)."""
    root = make_sysfs_tree(tmp_path / "pwm")
    with TargetProcess(target_exe, f"sysfs:{root}", lockstep=True) as t:
        active(t, daq)
        r = feed_from_another_sender(t, daq, 10, balance_mx=2000)
        assert r.state == "FAULT" and r.pulse_ns == NEUTRAL, r
        st = t.status()
        assert st["faults"] == "DAQ_TIMEOUT" and int(st["can_foreign"]) == 10, st


def test_arming_on_a_tunnel_restarted_under_the_target_says_what_to_do(
        target_exe: Path, tmp_path: Path, daq: CanDaq) -> None:
    """The target keeps the DAQ peer it first heard; a tunnel restarted beside it sends from
    a new port and feeds it nothing. Arming is refused for a stale DAQ, and the host's
    refusal names the cause and the remedy (it said only "DAQ not fresh")."""
    from sewt.host.link import arm_refusal

    root = make_sysfs_tree(tmp_path / "pwm")
    with TargetProcess(target_exe, f"sysfs:{root}", lockstep=True) as t:
        step(t, daq)  # the first tunnel: the target's DAQ peer
        feed_from_another_sender(t, daq, 5)  # the restarted one
        t.command("arm")  # the operator arms on it
        r = feed_from_another_sender(t, daq, 5)
        assert r.state == "DISARMED" and r.pulse_ns == NEUTRAL, r
        st = t.status()
        assert st["reject"] == "DAQ_not_fresh" and int(st["can_foreign"]) == 10, st
        assert "'sewt load --restart'" in arm_refusal(st)
    assert arm_refusal({"reject": "DAQ_not_fresh", "can_foreign": "0"}) == "DAQ not fresh"


def test_only_the_configured_peer_feeds_the_daq(target_exe: Path, tmp_path: Path,
                                                daq: CanDaq) -> None:
    """`--can udp:ADDR:PORT=PEER`: frames from 127.0.0.2 never count, from the peer they do."""
    root = make_sysfs_tree(tmp_path / "pwm")
    port = free_udp_port()
    with TargetProcess(target_exe, f"sysfs:{root}", lockstep=True, can_port=port,
                       extra_args=["--can", f"udp:127.0.0.1:{port}=127.0.0.1"]) as t:
        other = can.Bus(interface="sewt-udp", channel=f"127.0.0.1:{port}",
                        local_host="127.0.0.2")
        try:
            other.send_batch(frames(daq))
            step(t, daq)
        finally:
            other.shutdown()
        st = t.status()
        assert st["can_foreign"] == "1" and st["can_frames"] == "2", st


def test_a_second_interleaved_stream_is_a_daq_integrity_fault(target_exe: Path, tmp_path: Path,
                                                              daq: CanDaq) -> None:
    """Datagrams from the peer's own address whose sequence numbers go back: another
    stream is interleaving with the DAQ's."""
    root = make_sysfs_tree(tmp_path / "pwm")
    with TargetProcess(target_exe, f"sysfs:{root}", lockstep=True) as t:
        active(t, daq)
        t.send_raw(encode_datagram(frames(daq), 3), frames=2)  # seq 3 after ~32: backwards
        r = t.tick()
        assert r.state == "FAULT" and r.pulse_ns == NEUTRAL, r
        st = t.status()
        assert st["faults"] == "DAQ_INTEGRITY" and st["seq_anomalies"] == "1", st


def test_a_parked_roll_simulation_arms_after_any_input_and_reset_is_disarmed_only(
        target_exe: Path, tmp_path: Path, daq: CanDaq) -> None:
    """A large balance moment while DISARMED once spun the roll simulation to 2e25° (issue 10
    item 3). Not engaged, the model now parks it at rest (docs/control_law.md), so no input
    can leave a state out of range for arming: the state check at arm
    (`model_state_not_finite_or_out_of_range`) stays as defence in depth. `reset` is counted
    while DISARMED and refused while ARMED."""
    root = make_sysfs_tree(tmp_path / "pwm")
    with TargetProcess(target_exe, f"sysfs:{root}", lockstep=True) as t:
        t.command("reset")
        step(t, daq)
        assert t.status()["resets"] == "1"
        for _ in range(1500):
            r = step(t, daq, balance_mx=23000)
        assert r.state == "DISARMED" and r.flap_rad == [0.0] * 4
        t.command("arm")
        assert step(t, daq, balance_mx=0).state == "ARMED", t.status()
        assert t.status()["bad_state"] == "-"
        t.command("reset")  # not while ARMED
        step(t, daq, balance_mx=0)
        st = t.status()
        assert (st["resets"], st["reset_rejects"]) == ("1", "1"), st


def test_inject_without_allow_inject_is_refused(target_exe: Path, tmp_path: Path) -> None:
    root = make_sysfs_tree(tmp_path / "pwm")
    with TargetProcess(target_exe, f"sysfs:{root}", lockstep=True) as t:
        assert t.ask("inject slow 1000 5") == "refused: inject needs --allow-inject"
        assert t.ask("inject state 0 nan") == "refused: inject needs --allow-inject"


def test_default_daq_ranges_are_physical_and_fire(target_exe: Path, tmp_path: Path,
                                                  daq: CanDaq) -> None:
    """The default layout's plausibility (±150 m/s², ±120 N·m at 0.005 /count): 150 m/s² is
    accepted, one sample at 155 m/s² — well inside the 16-bit field — is OUT_OF_RANGE."""
    acc1 = next(s for s in daq.signals() if s.channel == "acc1")
    assert acc1.check_raw_range() == (-30000, 30000)
    root = make_sysfs_tree(tmp_path / "pwm")
    with TargetProcess(target_exe, f"sysfs:{root}", lockstep=True) as t:
        active(t, daq)
        assert step(t, daq, acc1=30000).state == "ACTIVE"
        r = step(t, daq, acc1=31000)
        assert r.state == "FAULT" and r.pulse_ns == NEUTRAL, r
        assert t.status()["faults"] == "OUT_OF_RANGE"


def _xcp(sock: socket.socket, packet: bytes) -> bytes:
    sock.send(struct.pack("<HH", len(packet), 0) + packet)
    data = sock.recv(2048)
    return data[4 : 4 + struct.unpack("<H", data[:2])[0]]


def _upload(sock: socket.socket, address: int, size: int) -> bytes:
    return _xcp(sock, struct.pack("<BBBBI", 0xF4, size, 0, 0, address))  # SHORT_UPLOAD


def test_xcp_readable_memory_holds_no_pointers(target_exe: Path, tmp_path: Path) -> None:
    """The target struct starts with its options, whose strings point into the stack (argv);
    the model holds CasADi's work pointers. Neither is readable; the telemetry is."""
    key = tmp_path / "xcp.key"
    key.write_text("ab" * 32 + "\n")
    port = free_udp_port()
    nm = subprocess.run(["nm", str(target_exe)], capture_output=True, text=True, check=True)
    target = next(int(ln.split()[0], 16) for ln in nm.stdout.splitlines()
                  if ln.split()[-1] == "target")
    a2l = A2l.load(target_exe.parent / "sewt-target.a2l")
    # the model's active parameters end its readable part; CasADi's pointers follow
    after_params = 8 + max(s.address for s in a2l.signals.values() if s.name.endswith("_active"))
    root = make_sysfs_tree(tmp_path / "pwm")
    with TargetProcess(target_exe, f"sysfs:{root}", lockstep=False,  # XCP is served per step
                       extra_args=["--xcp", f"127.0.0.1:{port}", "--key", str(key), "--no-rt",
                                   "--watchdog-ms", "0"]) as t:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            sock.settimeout(2.0)
            sock.connect(("127.0.0.1", port))
            assert _xcp(sock, b"\xff\x00")[:1] == b"\xff"  # CONNECT
            assert _upload(sock, a2l.signals["tm.step_counter"].address, 4)[:1] == b"\xff"
            assert _upload(sock, target, 8)[:1] == b"\xfe"  # target.opt.can_spec: refused
            assert _upload(sock, after_params, 8)[:1] == b"\xfe"  # model.arg[0]: refused
        assert t.status()["state"] == "DISARMED"


def test_a_bad_model_state_refuses_arming_with_its_reason_until_reset(
        target_exe: Path, tmp_path: Path, daq: CanDaq, default_layout: Layout) -> None:
    """Item 3's refusal on the live target. No input reaches a bad state any more (the
    test above), so the state is set by the test hook `inject state` (--allow-inject,
    DISARMED only) in the very step of the `arm`: the roll simulation beyond its range (the
    issue's 2e25°) and a NaN inner-loop state each refuse arming, with the state named;
    `reset` brings the states back and arming works."""
    import json

    states = [s["name"] for s in json.loads(
        (default_layout.gen / "manifest.json").read_text())["blocks"]["model"]["states"]]
    phi, k5 = states.index("roll_sim_phi_rad"), states.index("inner_loop_k5")
    root = make_sysfs_tree(tmp_path / "pwm")
    with TargetProcess(target_exe, f"sysfs:{root}", lockstep=True,
                       extra_args=["--allow-inject"]) as t:
        step(t, daq)
        for inject, named in ((f"inject state {phi} 3.5e23", "roll_sim_phi_rad=0x"),
                              (f"inject state {k5} nan", f"state[{k5}]=nan")):
            t.command(inject)
            t.command("arm")
            r = step(t, daq)
            st = t.status()
            assert r.state == "DISARMED" and r.pulse_ns == NEUTRAL, r
            assert st["reject"] == "model_state_not_finite_or_out_of_range", st
            assert st["bad_state"].startswith(named), st
            t.command("reset")
            step(t, daq)
        t.command("arm")
        assert step(t, daq).state == "ARMED", t.status()
        assert t.status()["bad_state"] == "-"
