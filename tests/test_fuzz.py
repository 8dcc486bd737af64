"""A short coverage-guided fuzzing run of the network-facing parsers (the long run is in the
README, with its figures). Needs clang with libFuzzer; .ci/run installs it."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("clang") is None, reason="needs clang + libclang-rt (libFuzzer)")
def test_fuzz_targets_run_clean_for_a_short_while(default_layout) -> None:
    env_build = str(default_layout.root)
    res = subprocess.run(
        [str(ROOT / "fuzz" / "build.sh"), env_build], capture_output=True, text=True, check=False
    )
    assert res.returncode == 0, res.stderr
    exe = Path(res.stdout.strip().splitlines()[-1]) / "fuzz_cannelloni"
    corpus = default_layout.root / "fuzz-corpus"
    corpus.mkdir(exist_ok=True)
    run = subprocess.run(
        [
            str(exe),
            "-max_total_time=10",
            "-max_len=4096",
            "-print_final_stats=1",
            f"-artifact_prefix={default_layout.root}/crash-",
            str(corpus),
            str(ROOT / "fuzz" / "seeds" / "cannelloni"),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    execs = int(re.search(r"stat::number_of_executed_units:\s*(\d+)", run.stderr).group(1))
    assert execs > 1000
