"""`sewt verify --lockstep`: the real target executable against the shared library."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

from sewt.codegen.build import default_cc
from sewt.codegen.build_target import build_target
from sewt.codegen.config import Config
from sewt.codegen.pipeline import Layout, ensure_built
from sewt.codegen.profiles import scenario_profile
from sewt.host.target_lockstep import run_lockstep


def test_cli_lockstep_is_bit_exact(default_lib, default_layout) -> None:
    res = subprocess.run(
        [sys.executable, "-m", "sewt.host.cli", "verify", "--lockstep", "--steps", "1500",
         "--quiet", "--build-dir", str(default_layout.root)],
        capture_output=True, text=True, check=False,
    )
    assert res.returncode == 0, res.stdout + res.stderr
    assert res.stdout == "bit-exact: 1 blocks, 4500 steps, 4 signals, 0 mismatches\n"


def test_lockstep_comparison_sees_a_target_built_from_other_definitions(
    default_lib, tmp_path
) -> None:
    other = Config.model_validate({"reference": {"zeta": 0.7}})
    layout = Layout(tmp_path)
    ensure_built(other, layout)
    build_target(layout.gen, layout.root, default_cc())
    u = scenario_profile(default_lib.defs, 1).inputs[:2500]  # stick full right from 1 s
    got = run_lockstep(layout.root, u, other)
    model, pwm = default_lib.instance("model"), default_lib.instance("pwm_map")
    want = pwm.run(model.run(u)[:, :4])
    assert np.array_equal(got[:1000], want[:1000])  # stick at zero: both neutral
    assert not np.array_equal(got.view(np.uint64), want.view(np.uint64))
