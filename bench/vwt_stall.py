"""The C virtual wind tunnel's own timing (issue 15): `sewt-vwt` free-running at 3 kHz for
60 s (SCHED_FIFO + mlockall when permitted), its DAQ frames sent to a UDP port nobody reads.
Every wake-up's lateness against its absolute deadline (CLOCK_MONOTONIC) is measured by the
tunnel itself: the worst one (`vwt_stall_max_us`), how many were more than 1 ms late (a
target step) and more than 5 ms (the target's DAQ timeout). A shared VM's stalls are the
machine's, so the run reports whether it was real-time and the load average beside them.
usage: bench/run --only vwt [--json]
"""

from __future__ import annotations

import os
import socket
import subprocess
from typing import Any

from bench.common import log
from sewt.codegen.config import Config
from sewt.host.c_vwt import ensure_vwt
from sewt.host.target_lockstep import free_udp_port, parse_reply

SECONDS = 60.0


def run(seconds: float = SECONDS) -> dict[str, Any]:
    exe = ensure_vwt(Config())
    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sink.bind(("127.0.0.1", 0))  # the DAQ goes here: a bound port, so no ICMP errors
    load_before = os.getloadavg()[0]
    proc = subprocess.run(
        [str(exe), "--can", f"127.0.0.1:{sink.getsockname()[1]}", "--pwm-port",
         str(free_udp_port()), "--control-port", str(free_udp_port()), "--gust-on",
         "--duration", repr(seconds)],
        capture_output=True, text=True, timeout=seconds + 60)
    sink.close()
    ready = proc.stdout.splitlines()[0] if proc.stdout else ""
    last = [ln for ln in proc.stdout.splitlines() if ln.startswith("vwt stopped:")]
    if proc.returncode != 0 or not last:
        raise RuntimeError(f"sewt-vwt failed: {proc.stdout}{proc.stderr}")
    st = parse_reply(last[0].removeprefix("vwt stopped:"))
    result = {
        "vwt_stall_max_us": int(st["max_late_us"]),
        "vwt_stalls_over_1ms": int(st["stalls"]),
        "vwt_stalls_over_5ms": int(st["stalls_5ms"]),
        "vwt_late_samples": int(st["late"]),
        "vwt_skipped_samples": int(st["skipped"]),
        "vwt_samples": int(st["samples"]),
        "vwt_seconds": seconds,
        "vwt_realtime": "realtime yes" in ready,
        "vwt_load_average": round((load_before + os.getloadavg()[0]) / 2, 1),
    }
    log(f"sewt-vwt {seconds:g} s: {result}")
    return result
