"""`sewt verify --lockstep`: the real target executable against the independent end-to-end
reference (codegen/target_reference.py), every stage, bit for bit."""

from __future__ import annotations

import re
import subprocess
import sys

import numpy as np

from sewt.codegen.build import default_cc
from sewt.codegen.build_target import build_target
from sewt.codegen.config import Config
from sewt.codegen.pipeline import Layout, ensure_built
from sewt.codegen.profiles import scenario_profile
from sewt.host.target_proof import Run, check_target, lockstep_runs

LINE = re.compile(r"bit-exact: 1 blocks, (\d+) steps, (\d+) signals, 0 mismatches\n")


def test_cli_lockstep_is_bit_exact(default_lib, default_layout) -> None:
    res = subprocess.run(
        [sys.executable, "-m", "sewt.host.cli", "verify", "--lockstep", "--steps", "1500",
         "--build-dir", str(default_layout.root)],
        capture_output=True, text=True, check=False,
    )
    assert res.returncode == 0, res.stdout + res.stderr
    m = LINE.fullmatch(res.stdout)
    assert m, res.stdout
    assert int(m.group(1)) > 4 * 1500  # three scenario windows, a random run, the calibration
    # every run moved the flaps, and the C limits engaged somewhere
    moved = re.findall(r"(scenario \d|random): flaps moved in (\d+) steps, C limits engaged "
                       r"in (\d+)", res.stderr)
    assert [r for r, _, _ in moved] == ["scenario 1", "scenario 2", "scenario 3", "random"]
    assert all(int(n) > 0 for _, n, _ in moved)
    assert sum(int(n) for _, _, n in moved) > 0


def test_scenario_windows_run_past_the_controller_switch_on(default_lib) -> None:
    defs = default_lib.defs
    runs = lockstep_runs(defs, 1500, 1)
    ctrl = [s.name for s in defs.model.inputs].index("ctrl_enable")
    s3 = runs[2].inputs[:, ctrl]
    assert s3[0] == 0.0 and s3[-1] == 1.0  # scenario 3 switches on at 6 s, inside the window


def test_a_target_built_from_other_definitions_is_caught_at_the_model_stage(
    default_lib, tmp_path
) -> None:
    other = Config.model_validate({"reference": {"zeta": 0.7}})
    layout = Layout(tmp_path)
    ensure_built(other, layout)
    build_target(layout.gen, layout.root, default_cc())
    report = check_target(layout.root, default_lib.defs, lockstep_runs(default_lib.defs, 800, 1))
    assert report.mismatch is not None
    line = report.line()
    assert line.startswith("NOT bit-exact: 1 blocks, ")
    # its parameters differ from the expected set: arming is refused, or the model differs
    assert re.search(r"stage supervisor, step \d+, signal state: target DISARMED vs reference "
                     r"A|stage model, step \d+, signal \S+: target 0x[0-9a-f]{16} .* vs "
                     r"reference 0x[0-9a-f]{16}", line), line


def test_a_run_whose_flaps_never_move_fails(default_lib, default_layout) -> None:
    """Controller off the whole run: bit-exact, but it proves nothing, so it fails."""
    build_target(default_layout.gen, default_layout.root, default_cc())
    defs = default_lib.defs
    quiet = scenario_profile(defs, 3).inputs[:600]  # before the 6 s switch-on
    report = check_target(default_layout.root, defs, [Run("controller off", quiet, {})])
    assert report.mismatch is None
    assert report.line().startswith("NOT bit-exact:")
    assert "the flaps never moved in controller off" in report.line()
    assert np.all(quiet[:, 1] == 0.0)
