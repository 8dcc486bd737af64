"""`sewt demo` (README command 1) end to end, in a fresh working directory."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest


@pytest.mark.slow
def test_demo_proves_runs_the_scenarios_and_writes_plots(tmp_path) -> None:
    res = subprocess.run([sys.executable, "-m", "sewt.host.cli", "demo", "--steps", "2000"],
                         cwd=tmp_path, capture_output=True, text=True, check=False)
    assert res.returncode == 0, res.stdout + res.stderr[-3000:]
    assert re.search(r"^bit-exact: 11 blocks, \d+ steps, \d+ signals, 0 mismatches$",
                     res.stdout, re.M)
    assert len(re.findall(r"^sil [1234]: +PASS", res.stdout, re.M)) == 4
    pngs = sorted(p.name for p in (tmp_path / "build" / "demo").glob("*.png"))
    assert pngs == ["sil_scenario1_fig11.png", "sil_scenario2_fig12.png",
                    "sil_scenario3_fig13.png", "sil_scenario3_fig14.png",
                    "sil_scenario4_engage.png"]
