"""Acceptance of issue 4: the built sewt-target, driven in lockstep through the UDP CAN
transport over the paper's scenarios, writes the same pulse widths as the shared library
fed the same inputs — bit for bit, every step."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from sewt.codegen.build_target import build_target
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import Layout
from sewt.codegen.profiles import scenario_profile
from sewt.host.target_lockstep import run_lockstep


@pytest.fixture(scope="module")
def target_exe(default_lib: ModelLibrary, default_layout: Layout) -> Path:
    return build_target(default_layout.gen, default_layout.root, "cc")


def library_pulses(lib: ModelLibrary, inputs: np.ndarray) -> np.ndarray:
    flaps = lib.instance("model").run(inputs)[:, :4]
    return lib.instance("pwm_map").run(flaps)


@pytest.mark.parametrize("scenario", [1, 3])
def test_lockstep_pulses_equal_the_library_bit_for_bit(
    scenario: int, default_lib: ModelLibrary, default_layout: Layout, target_exe: Path
) -> None:
    inputs = scenario_profile(default_lib.defs, scenario).inputs
    if scenario == 1:
        inputs = inputs[:8000]  # stick from 1 s: the roll-in, flaps at their largest
    ref = library_pulses(default_lib, inputs)
    got = run_lockstep(default_layout.root, inputs)
    assert got.shape == ref.shape == (inputs.shape[0], 4)
    moving = np.unique(ref, axis=0).shape[0]
    assert moving > 100, "the scenario must move the flaps, or the comparison proves little"
    diff = np.flatnonzero((got != ref).any(axis=1))
    assert diff.size == 0, f"first mismatch at step {diff[0]}: {got[diff[0]]} != {ref[diff[0]]}"
    assert got.view(np.int64).tolist() == ref.view(np.int64).tolist()  # bit patterns


AARCH64_CC, QEMU, SYSROOT = "aarch64-linux-gnu-gcc", "qemu-aarch64", "/usr/aarch64-linux-gnu"


@pytest.mark.skipif(
    shutil.which(AARCH64_CC) is None or shutil.which(QEMU) is None
    or not Path(SYSROOT).is_dir(),
    reason="needs Debian gcc-aarch64-linux-gnu and qemu-user (.ci/run installs them)",
)
def test_aarch64_target_under_qemu_is_bit_exact(default_lib: ModelLibrary,
                                                default_layout: Layout, tmp_path: Path) -> None:
    """The same executable for an ARM target (where GCC contracts FMA unless told not to),
    run under qemu-user, still writes the library's pulses bit for bit."""
    exe = build_target(default_layout.gen, tmp_path, AARCH64_CC)
    assert exe.read_bytes()[18] == 183  # ELF e_machine EM_AARCH64
    inputs = scenario_profile(default_lib.defs, 3).inputs[4000:9000]  # controller switches on
    ref = library_pulses(default_lib, inputs)
    got = run_lockstep(tmp_path, inputs, wrapper=[QEMU, "-L", SYSROOT])
    assert np.unique(ref, axis=0).shape[0] > 100
    assert got.view(np.int64).tolist() == ref.view(np.int64).tolist()


@pytest.mark.skipif(
    shutil.which(AARCH64_CC) is None or shutil.which(QEMU) is None
    or not Path(SYSROOT).is_dir(),
    reason="needs Debian gcc-aarch64-linux-gnu and qemu-user (.ci/run installs them)",
)
def test_aarch64_target_under_qemu_matches_the_end_to_end_reference(
        default_lib: ModelLibrary, default_layout: Layout, tmp_path: Path) -> None:
    """The cross-built executable (GCC contracts FMA on aarch64 unless told not to) against
    the Python reference, every stage: uneven DAQ frames, XCP calibration, C limits engaged."""
    from sewt.host.target_proof import check_target, lockstep_runs

    exe = build_target(default_layout.gen, tmp_path, AARCH64_CC)
    assert exe.read_bytes()[18] == 183  # ELF e_machine EM_AARCH64
    runs = lockstep_runs(default_lib.defs, 1000, 2)
    report = check_target(tmp_path, default_lib.defs, [runs[2], runs[3]],
                          wrapper=[QEMU, "-L", SYSROOT])
    assert report.mismatch is None and not report.problem, report.line()
    assert report.limited_steps["random"] > 0
