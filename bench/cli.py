"""CLI start-up: `sewt --version` and a one-shot verb (`sewt status`) against a running
target, beside a bare `python -c pass` measured in the same run (issue 14: --version within
3x a bare Python start, a one-shot verb within 0.5 s).

The target is the bench build (bench/loop.target_exe), deployed as an operator does it with
`sewt load` (free ports, no RT, the supervising agent started), so `status` goes through
the agent like at the tunnel; `sewt load --stop` ends it. Each figure is the median of
several runs after one warm-up (the VM is shared: the load average is reported beside).
PYTHONDONTWRITEBYTECODE is removed for the measured commands: an installed sewt is
byte-compiled by pip, and recompiling every module on each start is not what an operator
pays.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from bench.common import log
from bench.loop import TARGET_ROOT, target_exe
from sewt.host.ports import free_udp_port

RUNS = 7


def _sewt() -> list[str]:
    script = Path(sys.executable).parent / "sewt"
    return [str(script)] if script.is_file() else [sys.executable, "-m", "sewt.host.cli"]


ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def _median_s(argv: list[str], runs: int = RUNS) -> float:
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, timeout=120, env=ENV)
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, timeout=120, env=ENV)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def run() -> dict[str, Any]:
    sewt = _sewt()
    python_start = _median_s([sys.executable, "-c", "pass"])
    version = _median_s([*sewt, "--version"])
    helps = _median_s([*sewt, "--help"])
    log(f"cli: python -c pass {python_start:.3f} s, sewt --version {version:.3f} s, "
        f"--help {helps:.3f} s")
    target_exe()
    root = str(TARGET_ROOT)
    load = [*sewt, "load", "--build-dir", root, "--no-rt", "--xcp-port", str(free_udp_port()),
            "--cmd-port", str(free_udp_port()), "--can", f"udp:127.0.0.1:{free_udp_port()}",
            "--pwm", f"udp:127.0.0.1:{free_udp_port()}"]
    subprocess.run(load, check=True, stdout=subprocess.DEVNULL, timeout=180)
    try:
        status = _median_s([*sewt, "status", "--build-dir", root])
    finally:
        subprocess.run([*sewt, "load", "--stop", "--build-dir", root], check=False,
                       stdout=subprocess.DEVNULL, timeout=60)
    log(f"cli: sewt status (running target, through the agent) {status:.3f} s")
    return {"python_start_s": round(python_start, 4), "cli_version_s": round(version, 4),
            "cli_startup_s": round(version, 4), "cli_help_s": round(helps, 4),
            "cli_status_s": round(status, 4),
            "cli_version_over_python": round(version / python_start, 2),
            "cli_status_over_python": round(status / python_start, 2),
            "cli_load_average": round(os.getloadavg()[0], 1)}
