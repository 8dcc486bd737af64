"""The proof's own strength (issue 17): the CI subset of tests/mutation/ — one or more
mutants per stage (codegen, DAQ template, PWM output, target runtime, command port, glue,
build flags, flap limits), each applied to a scratch copy and killed by a named check."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib

import pytest

from sewt.paths import ROOT

MUTATION = ROOT / "tests" / "mutation"


def test_every_mutant_has_a_patch_and_known_checks() -> None:
    mutants = tomllib.loads((MUTATION / "mutants.toml").read_text())["mutant"]
    names = {m.get("patch", m["name"]) for m in mutants}
    assert {p.stem for p in (MUTATION / "patches").glob("*.patch")} == names
    for m in mutants:
        for check in m["checks"]:
            assert check in ("verify", "lockstep", "lockstep-distinct") or (
                check.startswith("pytest:") and (ROOT / check[7:]).is_file()), check
    survivors = {m["name"] for m in mutants if m.get("survivor")}
    assert len(survivors) == 6  # the survivors, the equivalent one included
    equivalent = {m["name"] for m in mutants if m.get("equivalent")}
    assert equivalent == {"flags-O3-native-no-contract", "target-flap12-swapped-default-design"}
    stages = {m["stage"].split(":")[0] for m in mutants if m.get("short")}
    assert len(stages) >= 7


@pytest.mark.slow
def test_short_mutation_run_kills_every_mutant(tmp_path) -> None:
    res = subprocess.run([sys.executable, str(MUTATION / "run.py"), "--short", "--scratch",
                          str(tmp_path)], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stdout + res.stderr[-2000:]
    m = re.search(r"kill rate: (\d+)/(\d+) non-equivalent mutants killed \(100 %\)", res.stdout)
    assert m and m.group(1) == m.group(2), res.stdout
    assert "SURVIVED" not in res.stdout
