#!/usr/bin/env python3
"""The failsafe outside the process, measured (issue 10 items 4 and 5): the target flies
ACTIVE with the flaps off neutral, PWM over UDP into a socket with kernel receive
timestamps (SO_TIMESTAMPNS); then

- `kill -STOP` for 300 ms and `kill -CONT`: the watchdog's neutral datagram after the last
  live one, the silence the watchdog reports, the gap the target reports (STEP_GAP);
- `kill -9`: the neutral datagram after the last live one, the silence the watchdog reports.

The DAQ comes from a Python thread, so this build gives it a 500 ms timeout.
usage: bench/failsafe.py [--runs N] [--json] [--no-rt]     (default 5 runs)
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import socket
import statistics
import struct
import sys
import threading
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.common import ROOT
from bench.loop import RunningTarget, start_target
from sewt.codegen.build_target import build_target
from sewt.codegen.config import Config
from sewt.codegen.interfaces import build_interfaces
from sewt.codegen.interfaces.can_daq import default_layout, layout_to_dict
from sewt.codegen.pipeline import Layout, ensure_built
from sewt.host.can_udp import UdpCanBus
from sewt.host.target_lockstep import daq_frames

NEUTRAL = (760000,) * 4
STICK = 0.2617993877991494
SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)


def _exe() -> tuple[Path, Config]:
    root = ROOT / "build" / "bench" / "failsafe"
    root.mkdir(parents=True, exist_ok=True)
    layout = layout_to_dict(default_layout())
    for m in layout["messages"]:
        m["timeout_ms"] = 500.0
    (root / "layout.json").write_text(json.dumps(layout))
    cfg = Config.model_validate({"daq": {"can_layout": str(root / "layout.json")}})
    built = Layout(root)
    ensure_built(cfg, built)
    return build_target(built.gen, built.root, "cc"), cfg


class Sink:
    """Every PWM datagram with its kernel receive time (ns) and its duty cycles."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, SO_TIMESTAMPNS, 1)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.seen: list[tuple[int, tuple[int, ...]]] = []
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    def run(self) -> None:
        while not self.stop.is_set():
            try:
                data, anc, _, _ = self.sock.recvmsg(64, socket.CMSG_SPACE(16))
            except (TimeoutError, OSError):
                continue
            ts = next((struct.unpack("qq", raw[:16]) for lvl, kind, raw in anc
                       if lvl == socket.SOL_SOCKET and kind == SO_TIMESTAMPNS), (0, 0))
            if len(data) == 28:
                self.seen.append((ts[0] * 1_000_000_000 + ts[1], struct.unpack(">7I", data)[3:]))

    def after_last_live_ms(self) -> float:
        seen = list(self.seen)
        live = max(i for i, (_, duty) in enumerate(seen) if duty != NEUTRAL)
        return (seen[live + 1][0] - seen[live][0]) / 1e6 if live + 1 < len(seen) else -1.0


def _fly(exe: Path, cfg: Config, extra: list[str], sink: Sink) -> tuple[RunningTarget, Any]:
    t = start_target(extra, pwm_sock=sink.sock, duration_s=60, exe=exe)
    bus = UdpCanBus(channel=f"127.0.0.1:{t.can_port}")
    frames = daq_frames(build_interfaces(cfg).can, dict.fromkeys(
        ["balance_mx", "acc1", "acc2", "acc3", "acc4"], 300))
    stop = threading.Event()

    def feed() -> None:
        while not stop.wait(0.001):
            bus.send_batch(frames)

    feeder = threading.Thread(target=feed, daemon=True)
    feeder.start()
    time.sleep(0.3)
    for text in (f"stick {STICK.hex()}", "ctrl 1", "gla 1", "arm"):
        t.command(text)
    end = time.monotonic() + 5
    while time.monotonic() < end and not (sink.seen and sink.seen[-1][1] != NEUTRAL):
        time.sleep(0.01)

    def close() -> None:
        stop.set()
        feeder.join()  # its last send before the socket closes
        bus.shutdown()

    return t, close


def _report_us(out: str) -> int:
    line = next(ln for ln in out.splitlines() if ln.startswith("sewt-watchdog:"))
    return int(line.split("heartbeat silent ")[1].split(" us")[0])


def run(runs: int = 5, realtime: bool = True) -> dict[str, Any]:
    exe, cfg = _exe()
    rt = [] if realtime else ["--no-rt"]
    res: dict[str, list[float]] = {k: [] for k in ("stop_neutral_after_ms", "stop_silence_ms",
                                                   "stop_gap_ms", "kill_neutral_after_ms",
                                                   "kill_silence_ms")}
    for _ in range(runs):
        sink = Sink()
        t, close = _fly(exe, cfg, [*rt, "--overrun-limit", "0", "--max-step-gap-ms", "150"],
                        sink)
        os.kill(t.proc.pid, signal.SIGSTOP)
        time.sleep(0.3)
        os.kill(t.proc.pid, signal.SIGCONT)
        time.sleep(0.1)
        st = t.status()
        res["stop_neutral_after_ms"].append(sink.after_last_live_ms())
        res["stop_silence_ms"].append(int(st["watchdog_silence_us"]) / 1e3)
        res["stop_gap_ms"].append(int(st["fault_gap_us"]) / 1e3)
        close()
        t.stop()
        sink.stop.set()
        sink = Sink()
        t, close = _fly(exe, cfg, [*rt, "--max-step-gap-ms", "5000"], sink)
        t.proc.send_signal(signal.SIGKILL)
        t.proc.wait()
        time.sleep(0.1)
        res["kill_neutral_after_ms"].append(sink.after_last_live_ms())
        close()
        res["kill_silence_ms"].append(_report_us(t.stop()) / 1e3)
        sink.stop.set()
    return {k: {"min": min(v), "median": statistics.median(v), "max": max(v), "n": len(v)}
            for k, v in res.items()} | {"realtime": realtime, "watchdog_ms": 20}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--no-rt", action="store_true")
    a = ap.parse_args()
    r = run(a.runs, not a.no_rt)
    print(json.dumps(r, indent=None if a.json else 1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
