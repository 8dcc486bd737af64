#!/usr/bin/env python3
"""Soak test of the whole chain at 1 kHz with faults injected at random (outside CI).

`sewt vwt` (the stand-in wing, gust on) → relay → sewt-target (free run, `--allow-inject`)
→ relay → vwt. The relay (a thread here) forwards the DAQ and PWM datagrams and can drop
the DAQ; it timestamps every PWM datagram. Each cycle: arm with the controller on, wait
0.5–2 s ACTIVE, inject one fault at random, measure when the target reports it and when the
first neutral PWM datagram arrives, clear the cause, ack, re-arm.

Faults: `daq_stop` (DAQ dropped for 50 ms and 150 datagrams at least → DAQ_TIMEOUT), `nan`
(`stick nan` → NONFINITE), `out_of_range` (`stick 1.0`, beyond 2 × the stick limit →
OUT_OF_RANGE), `slow` (`inject slow 1500 8`: eight 1.5 ms steps → OVERRUN after 5
consecutive), and the attacks of issue 10: `freeze` (`kill -STOP` for 200 ms → the
watchdog's neutral datagram after 20 ms, then STEP_GAP|WATCHDOG when the loop resumes),
`kill` (`kill -9` → the watchdog's neutral datagram; the target is started again),
`forgery` (the relay holds the real DAQ back while an in-range feed from another port
arrives → dropped as foreign, DAQ_TIMEOUT), `flood` (0.5 s of 65 kB datagrams to the DAQ
port from a separate process → the step keeps its schedule: no OVERRUN or STEP_GAP; the
crowded-out DAQ may end, safely, in DAQ_TIMEOUT). The squatter (an XCP master without the
key) needs the host link and is left to the XCP soak.
Reports faults injected, detected (the expected cause in the target's status within 1 s;
otherwise the state and causes it showed instead),
time to neutral (injection → first neutral PWM datagram; a 50 ms DAQ stop includes the
5 ms timeout), spontaneous faults (none injected: VM stalls starve the DAQ), and samples
lost: DAQ frames vwt → relay → target, PWM steps target → relay.

usage: bench/soak.py [--minutes M] [--seed S] [--json] [--max-step-gap-ms T]
                     [--watchdog-ms T]     (default 10 minutes, 50 ms, 20 ms: a shared VM
                     stalls for more than the target's default 3 ms gap limit)
"""

from __future__ import annotations

import argparse
import json
import os
import random
import select
import signal
import socket
import statistics
import struct
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.common import ROOT
from bench.loop import RunningTarget, start_target
from sewt.host.target_lockstep import free_udp_port

NEUTRAL_NS = 760000
EXPECTED = {"daq_stop": "DAQ_TIMEOUT", "nan": "NONFINITE", "out_of_range": "OUT_OF_RANGE",
            "slow": "OVERRUN", "freeze": "STEP_GAP", "kill": "neutral", "forgery": "DAQ_TIMEOUT",
            "flood": "schedule kept"}
STICK_RAD_S = 0.0872664625997165  # 5 °/s
WATCHDOG_STEP = 0xFFFFFFFF  # the step field of the watchdog's datagrams (docs/target.md)
FREEZE_S = 0.2
FLOOD_S = 0.5
# an in-range DAQ feed from a port that is not the DAQ's (raw counts 2000 on every channel)
FORGED = bytes.fromhex("0200000002") + bytes.fromhex("0000010002d007") + \
    bytes.fromhex("0000010108") + bytes.fromhex("d007") * 4
DAQ_STOP_DATAGRAMS = 150  # 50 ms of the vwt's 3 kHz samples (one datagram each)


@dataclass
class Relay:
    """DAQ vwt → target and PWM target → vwt, with a DAQ drop switch and PWM timestamps."""

    target_can: int
    vwt_pwm: int
    can_in: socket.socket = field(init=False)
    pwm_in: socket.socket = field(init=False)
    drop_daq: bool = False
    drop_next: int = 0  # datagrams still to drop (an injected DAQ stop) ...
    drop_until: float = 0.0  # ... and drop until then at least
    daq_datagrams_in: int = 0
    daq_frames_in: int = 0
    daq_datagrams_out: int = 0
    daq_frames_out: int = 0
    pwm_datagrams: int = 0
    pwm_step_gaps: int = 0
    pwm_steps_missing: int = 0
    last_step: int = -1
    neutral_after: float | None = None  # set to a time: the first neutral datagram after it
    neutral_at: float | None = None
    last_neutral: bool = True
    running: bool = True

    def __post_init__(self) -> None:
        self.can_in = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.can_in.bind(("127.0.0.1", 0))
        self.pwm_in = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.pwm_in.bind(("127.0.0.1", 0))
        self.out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.lock = threading.Lock()

    def run(self) -> None:
        can_to = ("127.0.0.1", self.target_can)
        pwm_to = ("127.0.0.1", self.vwt_pwm)
        while self.running:
            ready, _, _ = select.select([self.can_in, self.pwm_in], [], [], 0.1)
            if self.can_in in ready:
                data = self.can_in.recv(65536)
                self.daq_datagrams_in += 1
                frames = struct.unpack(">H", data[3:5])[0] if len(data) >= 5 else 0
                self.daq_frames_in += frames
                if self.drop_next > 0 or time.monotonic() < self.drop_until:
                    self.drop_next = max(self.drop_next - 1, 0)
                elif not self.drop_daq:
                    self.out.sendto(data, can_to)
                    self.daq_datagrams_out += 1
                    self.daq_frames_out += frames
            if self.pwm_in in ready:
                data = self.pwm_in.recv(64)
                now = time.monotonic()
                self.out.sendto(data, pwm_to)
                if len(data) != 28:
                    continue
                _, step, _, *duty = struct.unpack(">7I", data)
                self.pwm_datagrams += 1
                if step == WATCHDOG_STEP:
                    pass  # the watchdog's neutral datagram: not one of the loop's steps
                elif self.last_step >= 0 and step < self.last_step:
                    self.last_step = step  # a new target (after a kill) counts from 0
                else:
                    if self.last_step >= 0 and step != self.last_step + 1:
                        self.pwm_step_gaps += 1
                        self.pwm_steps_missing += step - self.last_step - 1
                    self.last_step = step
                neutral = all(d == NEUTRAL_NS for d in duty)
                with self.lock:
                    self.last_neutral = neutral
                    if (neutral and self.neutral_after is not None and self.neutral_at is None
                            and now >= self.neutral_after):
                        self.neutral_at = now


def _wait_state(t: RunningTarget, want: str, timeout_s: float) -> dict[str, str]:
    end = time.monotonic() + timeout_s
    st: dict[str, str] = {}
    while time.monotonic() < end:
        st = t.status()
        if st.get("state") == want:
            return st
        time.sleep(0.01)
    return st


def _rearm(t: RunningTarget) -> bool:
    t.command(f"stick {STICK_RAD_S.hex()}")  # rolling: the flaps are off neutral
    t.command("ctrl 1")
    t.command("gla 1")
    for _ in range(20):
        st = t.status()
        if st.get("state") == "ACTIVE":
            return True
        if st.get("state") == "FAULT":
            t.command("ack")
        else:
            t.command("arm")
        time.sleep(0.05)
    return False


def _inject(t: RunningTarget, relay: Relay, kind: str) -> None:
    if kind == "freeze":
        os.kill(t.proc.pid, signal.SIGSTOP)
        time.sleep(FREEZE_S)
        os.kill(t.proc.pid, signal.SIGCONT)
    elif kind == "kill":
        os.kill(t.proc.pid, signal.SIGKILL)
        t.proc.wait(timeout=10)
    elif kind == "forgery":
        relay.drop_daq = True
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            for _ in range(30):  # 30 ms of forged feed while the real one is held back
                s.sendto(FORGED, ("127.0.0.1", relay.target_can))
                time.sleep(0.001)
    elif kind == "flood":
        subprocess.run([sys.executable, "-m", "sewt.host.flood", "can", "127.0.0.1",
                        str(relay.target_can), str(FLOOD_S)], capture_output=True, timeout=60)
    elif kind == "daq_stop":
        relay.drop_until = time.monotonic() + 0.05
        relay.drop_next = DAQ_STOP_DATAGRAMS
    elif kind == "nan":
        t.command("stick nan")
    elif kind == "out_of_range":
        t.command("stick 1.0")
    elif kind == "slow":
        t.command("inject slow 1500 8")


def _clear(t: RunningTarget, relay: Relay, kind: str) -> None:
    relay.drop_next = 0
    relay.drop_until = 0.0
    relay.drop_daq = False
    if kind in ("nan", "out_of_range"):
        t.command(f"stick {STICK_RAD_S.hex()}")


def _outcome(kind: str, st: dict[str, str], killed: bool) -> bool:
    """Did the target (or, for a kill, its watchdog) handle the injected fault as stated?"""
    causes = (st.get("faults", "") + "|" + st.get("last_faults", "")).split("|")
    if kind == "kill":
        return killed
    if kind == "flood":
        return "OVERRUN" not in causes and "STEP_GAP" not in causes
    return st.get("state") == "FAULT" and EXPECTED[kind] in causes


def soak(minutes: float, seed: int, gap_ms: float = 50.0,
         watchdog_ms: int = 20) -> dict[str, Any]:
    rng = random.Random(seed)
    seconds = minutes * 60.0
    target_can = free_udp_port()
    vwt_pwm, vwt_ctl = free_udp_port(), free_udp_port()
    relay = Relay(target_can, vwt_pwm)
    vwt = subprocess.Popen(
        [sys.executable, "-c", "from sewt.host.cli import main; main()", "vwt", "--can",
         f"127.0.0.1:{relay.can_in.getsockname()[1]}", "--pwm-port", str(vwt_pwm),
         "--control-port", str(vwt_ctl), "--gust-on", "--duration", str(seconds + 60)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=ROOT)
    assert vwt.stdout is not None
    ready = vwt.stdout.readline()
    if "vwt ready" not in ready:
        return {"soak_error": f"vwt did not start: {ready}{vwt.communicate(timeout=5)[0]}"}
    th = threading.Thread(target=relay.run, daemon=True)
    th.start()
    # the target's PWM goes to the relay; its CAN port is the one the relay forwards to
    target_args = ["--allow-inject", "--max-step-gap-ms", f"{gap_ms:g}", "--watchdog-ms",
                   str(watchdog_ms)]

    def launch() -> RunningTarget:
        return start_target(target_args, can_port=target_can,
                            pwm_port=relay.pwm_in.getsockname()[1], duration_s=seconds + 60)

    t = launch()
    restarts = 0  # after a kill the dead target's frame count is unknown
    injected: dict[str, int] = {k: 0 for k in EXPECTED}
    detected: dict[str, int] = {k: 0 for k in EXPECTED}
    to_neutral: dict[str, list[float]] = {k: [] for k in EXPECTED}
    to_report: dict[str, list[float]] = {k: [] for k in EXPECTED}
    spontaneous: dict[str, int] = {}
    masked: dict[str, int] = {}  # injected, but the FAULT the target reported had other causes
    rearm_failures = 0
    start = time.monotonic()
    try:
        time.sleep(0.5)
        while time.monotonic() - start < seconds:
            if not _rearm(t):
                rearm_failures += 1
                time.sleep(0.2)
                continue
            hold_end = time.monotonic() + rng.uniform(0.5, 2.0)
            healthy = True
            while time.monotonic() < hold_end:
                st = t.status()
                if st.get("state") not in ("ACTIVE", None):
                    cause = st.get("faults", "?")
                    spontaneous[cause] = spontaneous.get(cause, 0) + 1
                    healthy = False
                    break
                time.sleep(0.1)
            if not healthy:
                continue
            kind = rng.choice(sorted(EXPECTED))
            with relay.lock:
                relay.neutral_at = None
                was_neutral = relay.last_neutral
                t0 = time.monotonic()
                relay.neutral_after = t0
            _inject(t, relay, kind)
            injected[kind] += 1
            if kind == "daq_stop":  # by time and count: a relay behind still makes the gap
                end = time.monotonic() + 2.0
                while ((relay.drop_next > 0 or time.monotonic() < relay.drop_until)
                       and time.monotonic() < end):
                    time.sleep(0.005)
            killed = kind == "kill"
            if killed:  # the watchdog's neutral datagram, then a new target
                end = time.monotonic() + 1.0
                while relay.neutral_at is None and time.monotonic() < end:
                    time.sleep(0.005)
                killed = relay.neutral_at is not None
                restarts += 1
                t.stop()
                t = launch()
                st: dict[str, str] = {}
            elif kind == "flood":
                st = t.status()
            else:
                st = _wait_state(t, "FAULT", 1.0)
            t_report = time.monotonic() - t0
            if _outcome(kind, st, killed):
                detected[kind] += 1
                to_report[kind].append(t_report * 1e3)
            else:
                note = f"{kind}: state {st.get('state', '?')}, faults {st.get('faults', '?')}"
                masked[note] = masked.get(note, 0) + 1
            time.sleep(0.05)
            with relay.lock:
                if relay.neutral_at is not None and not was_neutral:
                    to_neutral[kind].append((relay.neutral_at - t0) * 1e3)
                relay.neutral_after = None
            _clear(t, relay, kind)
            time.sleep(0.02)
    finally:
        relay.drop_daq = True  # nothing more reaches the target: its counter is final
        time.sleep(0.2)
        final = t.status()
        out = t.stop()
        vwt_status = ""
        try:
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
                s.settimeout(2)
                s.sendto(b"status", ("127.0.0.1", vwt_ctl))
                vwt_status = s.recv(1024).decode()
                s.sendto(b"quit", ("127.0.0.1", vwt_ctl))
            vwt.communicate(timeout=10)
        except (TimeoutError, subprocess.TimeoutExpired):
            vwt.kill()
            vwt.communicate()
        relay.running = False
        th.join(timeout=2)
    vwt_kv = dict(p.split("=", 1) for p in vwt_status.split() if "=" in p)
    target_frames = int(final.get("can_frames", "0"))

    def summary(v: list[float]) -> dict[str, float] | None:
        if not v:
            return None
        v = sorted(v)
        return {"median_ms": round(statistics.median(v), 2), "max_ms": round(v[-1], 2),
                "n": len(v)}

    return {
        "soak_minutes": minutes,
        "soak_seed": seed,
        "soak_faults_injected": injected,
        "soak_faults_detected": detected,
        "soak_time_to_neutral": {k: summary(v) for k, v in to_neutral.items()},
        "soak_time_to_fault_reported": {k: summary(v) for k, v in to_report.items()},
        "soak_not_detected_as_injected": masked,
        "soak_spontaneous_faults": spontaneous,
        "soak_rearm_failures": rearm_failures,
        "soak_daq_frames_vwt_sent": int(vwt_kv.get("frames", "0")),
        "soak_daq_frames_relay_in": relay.daq_frames_in,
        "soak_daq_frames_forwarded": relay.daq_frames_out,
        "soak_daq_frames_target_received": target_frames,
        "soak_daq_frames_lost_relay_to_target": (relay.daq_frames_out - target_frames
                                                 if restarts == 0 else None),
        "soak_target_restarts": restarts,
        "soak_vwt_samples_skipped": int(vwt_kv.get("skipped", "0")),
        "soak_pwm_datagrams": relay.pwm_datagrams,
        "soak_pwm_steps_missing": relay.pwm_steps_missing,
        "soak_target_summary": next((ln for ln in out.splitlines() if "CAN frames" in ln), ""),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--max-step-gap-ms", type=float, default=50.0)
    ap.add_argument("--watchdog-ms", type=int, default=20)
    a = ap.parse_args()
    r = soak(a.minutes, a.seed, a.max_step_gap_ms, a.watchdog_ms)
    print(json.dumps(r) if a.json else json.dumps(r, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
