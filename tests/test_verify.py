"""Bit-exact verification: passes on the pinned build, catches every kind of difference."""

from __future__ import annotations

import platform
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from sewt.codegen.build import build_library
from sewt.codegen.library import ModelLibrary
from sewt.codegen.verify import first_mismatch, verify


def _has_fma() -> bool:
    if platform.machine() not in ("x86_64", "AMD64"):
        return False
    try:
        return " fma " in open("/proc/cpuinfo").read()
    except OSError:
        return False


def test_pinned_build_is_bit_exact(default_lib) -> None:
    report = verify(default_lib, steps=4000, seed=3)
    assert report.mismatch is None, report.line()
    assert report.blocks == 1 + len(default_lib.defs.blocks)
    assert report.model_steps > 4000  # scenarios on top of the random steps
    assert re.fullmatch(r"bit-exact: 11 blocks, \d+ steps, \d+ signals, 0 mismatches",
                        report.line())


@pytest.mark.skipif(not _has_fma(), reason="CPU without FMA: contraction cannot change results")
def test_contracted_fma_build_is_caught(default_lib, default_layout, tmp_path) -> None:
    built = build_library(default_layout.gen, tmp_path, extra_cflags=["-ffp-contract=fast",
                                                                      "-mfma"])
    fma_lib = ModelLibrary(built.library, default_layout.gen / "sewt_ffi.h", default_lib.defs)
    report = verify(fma_lib, steps=2000, seed=3)
    assert report.mismatch is not None
    line = report.line()
    assert line.startswith("NOT bit-exact:")
    assert re.search(r"step \d+, signal \S+: C 0x[0-9a-f]{16} .* vs CasADi 0x[0-9a-f]{16}", line)


def test_a_changed_constant_in_the_c_is_caught(default_lib, default_layout, tmp_path) -> None:
    gen = tmp_path / "gen"
    shutil.copytree(default_layout.gen, gen)
    glue = gen / "sewt_reference_model.c"
    text = glue.read_text()
    assert "0.80000000000000004, /* zeta */" in text
    glue.write_text(text.replace("0.80000000000000004, /* zeta */",
                                 "0.80000000000000016, /* zeta */"))
    built = build_library(gen, tmp_path / "lib")
    lib = ModelLibrary(built.library, gen / "sewt_ffi.h", default_lib.defs)
    # The chained model is untouched (its own glue), the block alone is not.
    report = verify(lib, steps=1000, seed=1)
    assert report.mismatch is not None
    assert report.mismatch.block == "reference_model"


def test_first_mismatch_compares_bits_not_values() -> None:
    a = np.array([[0.0, 1.0]])
    b = np.array([[-0.0, 1.0]])  # equal as numbers, different bit patterns
    assert first_mismatch(a, b) == (0, 0, 1)
    nan = np.array([[np.nan, 1.0]])
    assert first_mismatch(nan, nan.copy()) is None  # same NaN bits compare equal


def test_cli_verify_prints_the_contract_line(default_layout) -> None:
    res = subprocess.run(
        [sys.executable, "-m", "sewt.host.cli", "verify", "--steps", "2000", "--quiet",
         "--build-dir", str(default_layout.root)],
        capture_output=True, text=True, check=False,
    )
    assert res.returncode == 0, res.stderr
    assert re.fullmatch(r"bit-exact: 11 blocks, \d+ steps, \d+ signals, 0 mismatches\n",
                        res.stdout)


def test_initialize_that_keeps_a_used_state_is_caught(default_lib, default_layout,
                                                      tmp_path) -> None:
    """Fresh zeroed memory hides an initialize() that forgets the state (the initial states
    are zero); sewt verify also initializes a USED instance and compares the defaults."""
    gen = tmp_path / "gen"
    shutil.copytree(default_layout.gen, gen)
    glue = gen / "sewt_roll_sim.c"
    text = glue.read_text()
    reset = "    m->x = sewt_roll_sim_initial_state;\n"
    assert text.count(reset) == 2  # initialize() and terminate()
    glue.write_text(text.replace(reset, "", 1))
    built = build_library(gen, tmp_path / "lib")
    lib = ModelLibrary(built.library, gen / "sewt_ffi.h", default_lib.defs)
    fresh = lib.instance("roll_sim")
    assert np.array_equal(fresh.get_state(), default_lib.defs.blocks["roll_sim"].initial_state())
    report = verify(lib, steps=1000, seed=1)
    assert report.mismatch is not None
    assert report.mismatch.block == "roll_sim"
    assert report.mismatch.profile == "initialize after random"
    assert report.mismatch.signal.startswith("x0.")
