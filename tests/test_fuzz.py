"""A short coverage-guided fuzzing run of the network-facing parsers (the long run is in the
README, with its figures). Needs clang with libFuzzer; .ci/run installs it."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
needs_clang = pytest.mark.skipif(shutil.which("clang") is None,
                                 reason="needs clang + libclang-rt (libFuzzer)")


def _build(default_layout) -> Path:
    res = subprocess.run([str(ROOT / "fuzz" / "build.sh"), str(default_layout.root)],
                         capture_output=True, text=True, check=False)
    assert res.returncode == 0, res.stderr
    return Path(res.stdout.strip().splitlines()[-1])


@pytest.mark.slow
@needs_clang
def test_fuzz_targets_run_clean_for_a_short_while(default_layout) -> None:
    out = _build(default_layout)
    for target in ("cannelloni", "xcp"):
        corpus = default_layout.root / f"fuzz-corpus-{target}"
        corpus.mkdir(exist_ok=True)
        run = subprocess.run(
            [str(out / f"fuzz_{target}"), "-max_total_time=8", "-max_len=4096",
             "-print_final_stats=1", f"-artifact_prefix={default_layout.root}/crash-{target}-",
             str(corpus), str(out / "seeds" / target)],
            capture_output=True, text=True, check=False,
        )
        assert run.returncode == 0, run.stderr[-2000:]
        execs = re.search(r"stat::number_of_executed_units:\s*(\d+)", run.stderr)
        assert execs is not None and int(execs.group(1)) > 1000, target


@needs_clang
def test_xcp_seeds_reach_unlocked_calibration_and_daq(default_layout) -> None:
    """The seed corpus is what lets the fuzzer past seed & key: prove that it does."""
    out = _build(default_layout)

    def stats(seed: str) -> dict[str, str]:
        res = subprocess.run([str(out / "fuzz_xcp"), str(out / "seeds" / "xcp" / seed)],
                             capture_output=True, text=True, check=True,
                             env={"FUZZ_XCP_STATS": "1", "PATH": "/usr/bin:/bin"})
        line = next(ln for ln in res.stderr.splitlines() if ln.startswith("rx="))
        return dict(kv.split("=") for kv in line.split())

    cal = stats("calibrate")
    assert cal["writes_accepted"] == "1" and cal["writes_rejected"] == "1"  # 2.0 > bound 1.0
    assert cal["active0"] == "0.5" and cal["commits"] == "1"
    assert int(stats("daq")["dto"]) >= 3
