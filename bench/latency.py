"""Latency from a DAQ frame's arrival to the PWM write that uses it, on the free-running
target: median, p99, max over N trials.

Each trial starts a fresh target (`--pwm udp:` into a socket bound here first), and a C
probe (bench/c/latency_probe.c) feeds zero DAQ at 3 kHz per message, arms with the
controller on, waits until ACTIVE with the pulses at neutral for 80 ms, then sends one
datagram stepping the balance moment and timestamps the first PWM datagram whose pulses
left neutral. The target is built with the `robust` inner loop (H∞), which has direct
feedthrough from the balance moment (up to 4.5e-4 rad per N·m), so that datagram is the
write of the first step that used the frame: the runtime's path is measured, not a control
law's dynamics. (The shipped `structured` default has none: it filters the measured moment,
and its first visible PWM change came 7 steps after the frame: 6.6 ms, not the runtime.) A
fresh target per trial because the controller state is not reset by disarm/arm or ctrl 0/1:
after one step the pulses never return to neutral. The figure includes two loopback UDP
hops (probe → target → probe) and the wait for the next 1 ms step (the probe sends at a
random phase: uniform in 0..1 ms on an ideal clock, median ≈ 0.5 ms); `daq_to_pwm_excess_*`
is what is left beyond that wait, measured against the best case: the step's PWM datagram
arriving as early after its period start as the fastest of the last 64 (this one included),
i.e. extra wake latency and TET. Once ACTIVE the probe polls its socket without sleeping,
so every arrival is timed when the datagram lands: a sleeping probe's own wake-up (an idle
vCPU woken late) was timed as the target's before — excess p99 125–144 µs on a quiet
machine, 28.5 µs polling. The transport baseline, measured in the same run, is a
loopback UDP round trip between two threads.
"""

from __future__ import annotations

import math
import socket
import statistics
import subprocess
import threading
import time
from typing import Any

from bench.common import log
from bench.loop import c_tool, start_target, target_exe

STEP_RAW = 10000  # balance moment counts (50 N·m at the default scale), inside the range
DESIGN = "robust"  # an inner loop with direct feedthrough from the balance moment


def _trial(probe: str) -> tuple[float | None, float | None, str]:
    pwm = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    pwm.bind(("127.0.0.1", 0))
    t = start_target(pwm_sock=pwm, exe=target_exe(DESIGN))
    try:
        res = subprocess.run([probe, str(pwm.fileno()), str(t.can_port), str(t.cmd_port),
                              str(STEP_RAW), "3000"], pass_fds=[pwm.fileno()],
                             capture_output=True, text=True, timeout=20)
    finally:
        t.stop()
    kv = dict(p.split("=", 1) for p in res.stdout.split() if "=" in p)
    ns = int(kv.get("latency_ns", "-1"))
    if ns < 0:
        return None, None, kv.get("reason", res.stdout.strip() or res.stderr.strip())
    steps = int(kv["pwm_step"]) - int(kv["pwm_before"])
    return ns / 1e3, int(kv["excess_ns"]) / 1e3, f"steps_after={steps}"


def _stats(values: list[float], name: str) -> dict[str, float]:
    v = sorted(values)
    return {f"{name}_median_us": round(statistics.median(v), 1),
            f"{name}_p99_us": round(v[max(0, math.ceil(0.99 * len(v)) - 1)], 1),  # nearest rank
            f"{name}_max_us": round(v[-1], 1), f"{name}_min_us": round(v[0], 1)}


def udp_round_trip_us(n: int = 500) -> float:
    """Median loopback UDP round trip between two threads: the transport's share."""
    a = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    b = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    a.bind(("127.0.0.1", 0))
    b.bind(("127.0.0.1", 0))
    b.settimeout(2)
    a.settimeout(2)

    def echo() -> None:
        for _ in range(n):
            try:
                data, addr = b.recvfrom(64)
            except TimeoutError:
                return
            b.sendto(data, addr)

    th = threading.Thread(target=echo)
    th.start()
    rtts = []
    for _ in range(n):
        t0 = time.perf_counter_ns()
        a.sendto(b"x" * 28, b.getsockname())
        try:
            a.recv(64)
        except TimeoutError:
            break
        rtts.append((time.perf_counter_ns() - t0) / 1e3)
    th.join()
    a.close()
    b.close()
    return statistics.median(rtts) if rtts else float("nan")


def run(trials: int = 100, budget_s: float = 90.0) -> dict[str, Any]:
    probe = str(c_tool("latency_probe"))
    log(f"latency: up to {trials} trials of DAQ step → first PWM datagram that moved")
    lat: list[float] = []
    excess: list[float] = []
    failures: dict[str, int] = {}
    after: dict[str, int] = {}
    deadline = time.monotonic() + budget_s
    for _ in range(trials):
        if time.monotonic() > deadline:
            break
        us, ex, note = _trial(probe)
        if us is None or ex is None:
            failures[note] = failures.get(note, 0) + 1
        else:
            lat.append(us)
            excess.append(ex)
            after[note] = after.get(note, 0) + 1
    rtt = udp_round_trip_us()
    if not lat:
        return {"daq_to_pwm_error": f"no trial succeeded: {failures}"}
    return {
        **_stats(lat, "daq_to_pwm"),
        **_stats(excess, "daq_to_pwm_excess"),
        "daq_to_pwm_trials": len(lat),
        "daq_to_pwm_failed_trials": failures,
        "daq_to_pwm_pwm_steps_after_send": after,
        "udp_round_trip_median_us": round(rtt, 1),
        "daq_to_pwm_design": DESIGN,
        "daq_to_pwm_method": ("fresh target per trial, C probe: send balance step, first "
                              "PWM UDP datagram off neutral; includes 2 loopback hops and "
                              "the wait for the next 1 ms step, sent at a random phase; "
                              "excess = beyond that wait, over the fastest of "
                              "the last 64 PWM datagrams; p99 = nearest rank"),
    }


if __name__ == "__main__":
    import json
    import sys

    print(json.dumps(run(int(sys.argv[1]) if len(sys.argv) > 1 else 100), indent=1))
