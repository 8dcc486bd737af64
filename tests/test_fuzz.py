"""A short coverage-guided fuzzing run of the network-facing parsers (the long run is
`fuzz/run 300`, figures in the README). Needs clang with libFuzzer, and llvm (llvm-cov,
llvm-profdata) for the handler coverage; .ci/run installs them."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
needs_clang = pytest.mark.skipif(shutil.which("clang") is None,
                                 reason="needs clang + libclang-rt (libFuzzer)")
needs_llvm_cov = pytest.mark.skipif(
    not any(shutil.which(t) for t in ("llvm-cov", "llvm-cov-14")),
    reason="needs llvm (llvm-cov, llvm-profdata) for the handler coverage")


def _build(default_layout) -> Path:
    res = subprocess.run([str(ROOT / "fuzz" / "build.sh"), str(default_layout.root)],
                         capture_output=True, text=True, check=False, timeout=900)
    assert res.returncode == 0, res.stderr
    return Path(res.stdout.strip().splitlines()[-1])


def _fuzz(out: Path, target: str, corpus: Path, seconds: int, max_len: int) -> int:
    run = subprocess.run(
        [str(out / f"fuzz_{target}"), f"-max_total_time={seconds}", f"-max_len={max_len}",
         "-print_final_stats=1", f"-artifact_prefix={corpus.parent}/crash-{target}-",
         str(corpus), str(out / "seeds" / target)],
        capture_output=True, text=True, check=False, timeout=seconds + 300,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    execs = re.search(r"stat::number_of_executed_units:\s*(\d+)", run.stderr)
    assert execs is not None
    return int(execs.group(1))


@pytest.mark.slow
@needs_clang
@needs_llvm_cov
def test_fuzz_targets_run_clean_and_reach_every_xcp_handler(default_layout) -> None:
    out = _build(default_layout)
    corpora = {}
    for target, max_len in (("cannelloni", 4096), ("xcp", 512)):
        corpora[target] = default_layout.root / f"fuzz-corpus-{target}"
        corpora[target].mkdir(exist_ok=True)
        assert _fuzz(out, target, corpora[target], 10, max_len) > 1000, target
    cov = subprocess.run(
        [sys.executable, str(ROOT / "fuzz" / "coverage.py"), str(out / "cov" / "fuzz_xcp"),
         str(corpora["xcp"]), str(out / "seeds" / "xcp"), "--require-all"],
        capture_output=True, text=True, check=False, timeout=600)
    assert cov.returncode == 0, cov.stdout + cov.stderr
    table = cov.stdout.splitlines()
    handlers = {line.split()[1] for line in table[1:-1]}
    assert {"cmd_write_daq", "cmd_start_stop_synch", "cmd_unlock", "cmd_short_download"} <= \
        handlers
    m = re.fullmatch(r"handlers reached: (\d+)/(\d+)", table[-1])
    assert m is not None and m.group(1) == m.group(2) and int(m.group(2)) >= 25


def _stats(out: Path, seed: str) -> dict[str, str]:
    res = subprocess.run([str(out / "fuzz_xcp"), str(out / "seeds" / "xcp" / seed)],
                         capture_output=True, text=True, check=True, timeout=60,
                         env={"FUZZ_XCP_STATS": "1", "PATH": os.environ.get("PATH", "")})
    line = next(ln for ln in res.stderr.splitlines() if ln.startswith("rx="))
    return dict(kv.split("=") for kv in line.split())


@needs_clang
def test_xcp_seeds_reach_unlocked_calibration_and_daq(default_layout) -> None:
    """The seed corpus is what lets the fuzzer past seed & key and into DAQ: prove it."""
    out = _build(default_layout)
    for variant in ("", "_stepped"):
        cal = _stats(out, "calibrate" + variant)
        assert cal["writes_accepted"] == "1" and cal["writes_rejected"] == "1"  # 2.0 > 1.0
        assert cal["active0"] == "0.5" and cal["commits"] == "1"
        assert int(_stats(out, "daq" + variant)["dto"]) >= 3
        locked = _stats(out, "issue9" + variant)  # no key: every DAQ command refused
        assert locked["errors"] == "29" and locked["dto"] == "0"
        k = _stats(out, "keyed" + variant)  # tagged answers, up to the largest (no abort)
        assert k["auth_accepted"] == "4" and k["auth_rejected"] == "2"  # replay, bad tag
        assert k["writes_accepted"] == "1" and k["writes_rejected"] == "1"  # plain: refused
        assert k["active0"] == "0.5"
        s = _stats(out, "issue9_unlocked" + variant)
        # the 19 big WRITE_DAQs refused, the list runs as selected, nothing dropped
        assert int(s["errors"]) >= 19 and int(s["dto"]) >= 2 and s["dto_dropped"] == "0"
