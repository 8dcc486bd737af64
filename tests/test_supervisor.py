"""The supervisor's transitions that the fault tests do not already walk, on the real
process in lockstep, and the state table in docs/supervisor.md against the C."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from sewt.codegen.build_target import build_target
from sewt.codegen.config import Config
from sewt.codegen.interfaces import CanDaq, build_interfaces
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import Layout
from sewt.host.target_lockstep import StepResult, TargetProcess, daq_frames, make_sysfs_tree
from sewt.paths import TARGET_C

NEUTRAL = [760000] * 4
STICK = 0.2617993877991494


@pytest.fixture(scope="module")
def target_exe(default_lib: ModelLibrary, default_layout: Layout) -> Path:
    return build_target(default_layout.gen, default_layout.root, "cc")


@pytest.fixture
def daq() -> CanDaq:
    return build_interfaces(Config()).can


def step(t: TargetProcess, daq: CanDaq) -> StepResult:
    t.send_frames(daq_frames(daq, dict.fromkeys(["balance_mx", "acc1", "acc2", "acc3", "acc4"],
                                                200)))
    return t.tick()


def started(exe: Path, tmp: Path) -> TargetProcess:
    return TargetProcess(exe, f"sysfs:{make_sysfs_tree(tmp / 'pwm')}", lockstep=True)


def test_armed_waits_for_the_controller_and_fades_back(target_exe: Path, tmp_path: Path,
                                                       daq: CanDaq) -> None:
    with started(target_exe, tmp_path) as t:
        t.set_operator(STICK, 0.0, 1.0)
        step(t, daq)
        t.command("arm")
        for _ in range(5):  # armed, controller off: neutral
            r = step(t, daq)
            assert (r.state, r.pulse_ns) == ("ARMED", NEUTRAL)
        t.command("ctrl 1")
        r = step(t, daq)
        assert r.state == "ACTIVE"
        for _ in range(3000):  # the engaged controller fades in from neutral, up to > 1°
            r = step(t, daq)
            if max(abs(p - n) for p, n in zip(r.pulse_ns, NEUTRAL, strict=True)) > 10_000:
                break
        assert r.pulse_ns != NEUTRAL
        # controller off: the model fades its flaps out at the slew rate, the target follows
        # (no jump), and only at exactly zero does the state fall back to ARMED
        t.command("ctrl 0")
        seen_fading = False
        for _ in range(2000):
            r = step(t, daq)
            if r.state == "ARMED":
                break
            seen_fading |= r.pulse_ns != NEUTRAL
        assert r.state == "ARMED" and r.pulse_ns == NEUTRAL and seen_fading


def test_fault_ignores_arm_and_disarm_until_ack(target_exe: Path, tmp_path: Path,
                                                daq: CanDaq) -> None:
    with started(target_exe, tmp_path) as t:
        t.set_operator(STICK, 1.0, 1.0)
        step(t, daq)
        t.command("arm")
        assert step(t, daq).state == "ACTIVE"
        t.command("gla 0.25")
        assert step(t, daq).state == "FAULT"
        t.command("gla 1")
        for command in ("arm", "disarm", "arm"):
            t.command(command)
            r = step(t, daq)
            assert (r.state, r.pulse_ns) == ("FAULT", NEUTRAL)
        t.command("ack")
        assert step(t, daq).state == "DISARMED"  # never straight back to ACTIVE
        assert t.status()["last_faults"] == "OUT_OF_RANGE"


def test_documented_table_matches_the_code() -> None:
    doc = (Path(__file__).resolve().parent.parent / "docs" / "supervisor.md").read_text()
    code = (TARGET_C / "supervisor.c").read_text() + (TARGET_C / "supervisor.h").read_text()
    states = re.findall(r"SUP_(BOOT|DISARMED|ARMED|ACTIVE|FAULT)\b", code)
    for s in set(states):
        assert f"| {s} |" in doc, s
    faults = re.findall(r"SUP_FAULT_([A-Z_]+) = 1u << (\d)", code)
    assert len(faults) == 6  # HOST_LINK joined with the XCP host link (issue 5)
    for name, bit in faults:
        assert re.search(rf"\| {name} \|.*\| 0x{1 << int(bit):02x} \|", doc), name
