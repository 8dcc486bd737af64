"""Gaps the issue-10 audit found (docs/supervisor.md, "Issue 10: each item's test"), against
the real sewt-target in lockstep with a temporary sysfs PWM tree:

- item 17: `quit` on the local command port is unauthenticated on purpose (docs/target.md):
  it must be what the documentation says, a clean stop with every flap written neutral,
  even while ACTIVE, and under `--xcp` it is the one command besides status/tick that the
  text port still takes (arm is refused there)."""

from __future__ import annotations

import secrets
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
