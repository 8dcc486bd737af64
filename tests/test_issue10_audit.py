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

import os
import secrets
import signal
import socket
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
        for _ in range(30):  # past the engagement fade: the flaps are deflected
            r = _step(t, daq)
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
