"""The supervisor's transitions that the fault tests do not already walk, on the real
process in lockstep, and the state and fault tables in docs/supervisor.md against the C:
the transitions the code makes are exactly the documented ones."""

from __future__ import annotations

import random
import re
from pathlib import Path

import pytest
import supervisor_ffi

from sewt.codegen.build_target import build_target
from sewt.codegen.config import Config
from sewt.codegen.interfaces import CanDaq, build_interfaces
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import Layout
from sewt.host.target_lockstep import StepResult, TargetProcess, daq_frames, make_sysfs_tree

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


DOC = Path(__file__).resolve().parent.parent / "docs" / "supervisor.md"
STATE_NAMES = ("BOOT", "DISARMED", "ARMED", "ACTIVE", "FAULT")


def documented_transitions() -> set[tuple[str, str]]:
    """(from, to) for every `→ STATE` in the "left by" column of the doc's state table."""
    out = set()
    for line in DOC.read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 4 and cells[0] in STATE_NAMES:
            out |= {(cells[0], to) for to in re.findall(r"→ ([A-Z]+)", cells[3])}
    return out


@pytest.fixture(scope="module")
def c(tmp_path_factory: pytest.TempPathFactory):
    return supervisor_ffi.build(tmp_path_factory.mktemp("sup"))


def test_documented_transitions_are_the_codes_both_ways(c) -> None:
    """Drive the C supervisor with random inputs (every field of sup_inputs_t, from the
    header): every transition it makes is in the doc's table, and every transition in the
    table is made."""
    ffi, lib = c
    fields = [name for name, _ in ffi.typeof("sup_inputs_t").fields]
    rng = random.Random(10)
    seen = set()
    for _ in range(200):
        s = ffi.new("supervisor_t *")
        lib.supervisor_initialize(s)
        lib.supervisor_boot_done(s)
        seen.add(("BOOT", STATE_NAMES[int(s.state)]))
        for _ in range(50):
            before = STATE_NAMES[int(s.state)]
            # mostly healthy, so that ARMED/ACTIVE are reached and left every way
            k = {f: rng.random() < P_TRUE.get(f, 0.97) for f in fields}
            after = STATE_NAMES[int(lib.supervisor_step(s, ffi.new("sup_inputs_t *", k)))]
            if after != before:
                seen.add((before, after))
    documented = documented_transitions()
    assert seen - documented == set(), "transitions the code makes, missing from the doc"
    assert documented - seen == set(), "transitions the doc promises, never made"


# how often each input is true (default 0.97: the health checks); a fault cause is rare
P_TRUE = {"overrun_limit": 0.02, "host_link_lost": 0.02, "step_gap": 0.02,
          "watchdog_tripped": 0.02, "daq_integrity": 0.02, "model_state_bad": 0.02,
          "arm_request": 0.2, "disarm_request": 0.05, "ack_request": 0.2, "ctrl_enabled": 0.7,
          "flaps_at_zero": 0.3}


def test_documented_fault_bits_match_the_code() -> None:
    from sewt.host.link import FAULTS

    doc = DOC.read_text()
    for bit, name in enumerate(FAULTS):
        assert re.search(rf"\| {name} \|.*\| 0x{1 << bit:02x} \|", doc), name
