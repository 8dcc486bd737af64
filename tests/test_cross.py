"""Cross-target proof: the stand-alone runner, natively and for aarch64 under qemu-user."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys

import pytest

from sewt.codegen.build import build_runner
from sewt.codegen.runner import RunnerLibrary
from sewt.codegen.verify import verify

AARCH64_CC, QEMU = "aarch64-linux-gnu-gcc", "qemu-aarch64"
needs_aarch64 = pytest.mark.skipif(
    shutil.which(AARCH64_CC) is None or shutil.which(QEMU) is None,
    reason="needs Debian gcc-aarch64-linux-gnu and qemu-user (.ci/run installs them)",
)


def test_native_runner_is_bit_exact(default_lib, default_layout, tmp_path) -> None:
    exe = build_runner(default_layout.gen, tmp_path, "cc")
    report = verify(RunnerLibrary(exe, default_lib.defs), steps=1000, seed=5)
    assert report.mismatch is None, report.line()


@needs_aarch64
def test_aarch64_under_qemu_is_bit_exact_and_contraction_is_caught(
    default_lib, default_layout, tmp_path
) -> None:
    exe = build_runner(default_layout.gen, tmp_path / "pinned", AARCH64_CC)
    assert open(exe, "rb").read(20)[18] == 183  # ELF e_machine EM_AARCH64
    report = verify(RunnerLibrary(exe, default_lib.defs, [QEMU]), steps=2000, seed=2)
    assert report.mismatch is None, report.line()
    # What aarch64 GCC does without the pinned flag: contract into FMA. Must be caught.
    fused = build_runner(default_layout.gen, tmp_path / "fused", AARCH64_CC,
                         ["-ffp-contract=fast"])
    report = verify(RunnerLibrary(fused, default_lib.defs, [QEMU]), steps=2000, seed=2)
    assert report.mismatch is not None
    assert report.line().startswith("NOT bit-exact:")


@needs_aarch64
def test_cli_cross_verify_prints_the_contract_line(default_layout) -> None:
    res = subprocess.run(
        [sys.executable, "-m", "sewt.host.cli", "verify", "--cc", AARCH64_CC, "--runner", QEMU,
         "--steps", "1000", "--quiet", "--build-dir", str(default_layout.root)],
        capture_output=True, text=True, check=False,
    )
    assert res.returncode == 0, res.stderr
    assert re.fullmatch(r"bit-exact: 11 blocks, \d+ steps, \d+ signals, 0 mismatches\n",
                        res.stdout)


def test_float_build_is_within_the_stated_tolerance(default_lib, tmp_path) -> None:
    from sewt.codegen.verify_float import FLOAT_TOLERANCE, verify_float

    report = verify_float(default_lib.defs, tmp_path, "cc", [])
    assert report.steps == 65000 and report.signals == len(default_lib.defs.model.outputs)
    assert report.worst_fraction > 0  # single precision does differ: the check is real
    assert report.worst_fraction <= FLOAT_TOLERANCE, report.line()
    header = (tmp_path / "gen" / "sewt_types.h").read_text()
    assert "typedef float sewt_real_t;" in header and "#define SEWT_REAL_SIZE 4" in header


def test_a_hung_runner_is_stopped_with_one_line(tmp_path, monkeypatch) -> None:
    """The emulator that runs the cross build (issue 9 §3): a runner that never answers ends
    in one UserError line within the runner timeout, its process group killed."""
    import pytest

    from sewt.codegen import runner
    from sewt.codegen.chain import build_definitions
    from sewt.codegen.config import Config
    from sewt.errors import UserError

    hang = tmp_path / "hang"
    hang.write_text("#!/bin/sh\nsleep 600\n")
    hang.chmod(0o755)
    monkeypatch.setattr(runner, "RUNNER_TIMEOUT_S", 1.0)
    lib = runner.RunnerLibrary(tmp_path / "sewt-verify-runner", build_definitions(Config()),
                               [str(hang)])
    with pytest.raises(UserError, match=r"did not finish within 1 s \(stopped\)"):
        lib.instance("roll_sim")
