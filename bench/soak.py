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
crowded-out DAQ may end, safely, in DAQ_TIMEOUT). With the host link (`--xcp-transport
udp|tcp`, the default udp; `--no-xcp` for the text port alone) a keyed supervising host runs
as a process of its own (`bench/soak.py --host ...`, authenticated heartbeat) and three more:
`xcp_flood` (0.5 s of datagrams packed with GET_SEED, or on TCP packed GET_SEED/UNLOCK on
more connections than the target keeps, none reading → the schedule is kept and the
supervising session survives: no OVERRUN, STEP_GAP or HOST_LINK), `squatter` (the host is
killed -9, a master without the key CONNECTs at once and holds the link if it can →
HOST_LINK, neutral within the link timeout (UDP: the dead host's heartbeat ages out) or the
next step (TCP: its connection closes); then a new keyed host pre-empts the squatter and the
next cycle arms again), `disarm_any` (a source that is not the master sends CONNECT, then
DISARM without the key → DISARMED).
Reports faults injected, detected (the expected cause in the target's status within 1 s;
otherwise the state and causes it showed instead),
time to neutral (injection → first neutral PWM datagram; a 50 ms DAQ stop includes the
5 ms timeout), spontaneous faults (none injected: VM stalls starve the DAQ), and samples
lost: DAQ frames vwt → relay → target, PWM steps target → relay. PWM steps are numbered in
the datagram: a missing number is a datagram the target sent (it counts write errors) that
did not reach the relay; the relay's PWM socket reports how many datagrams the kernel dropped
on it because its buffer was full (SO_RXQ_OVFL), so the loss is split into "at the receiver"
(the Python relay, starved) and "elsewhere" (the rest: at the target). The PWM socket gets
8 MB of buffer (SO_RCVBUFFORCE) and a thread of its own.

usage: bench/soak.py [--minutes M] [--seed S] [--json] [--max-step-gap-ms T]
                     [--watchdog-ms T] [--xcp-transport udp|tcp | --no-xcp]
                     [--link-timeout-ms T] [--daq-timeout-ms T]
                     (default 10 minutes, 50 ms, 20 ms, udp, 1000 ms, 5 ms: a shared VM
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
XCP_EXPECTED = {"xcp_flood": "schedule kept", "squatter": "HOST_LINK",
                "disarm_any": "DISARMED"}
SO_RXQ_OVFL = 40  # Linux: the socket's kernel drop count comes with every datagram
PWM_RCVBUF = 8 << 20
STICK_RAD_S = 0.0872664625997165  # 5 °/s
WATCHDOG_STEP = 0xFFFFFFFF  # the step field of the watchdog's datagrams (docs/target.md)
FREEZE_S = 0.2
FLOOD_S = 0.5
# an in-range DAQ feed from a port that is not the DAQ's (raw counts 2000 on every channel)
FORGED = bytes.fromhex("0200000002") + bytes.fromhex("0000010002d007") + \
    bytes.fromhex("0000010108") + bytes.fromhex("d007") * 4
DAQ_STOP_DATAGRAMS = 150  # 50 ms of the vwt's 3 kHz samples (one datagram each)
DAQ_TIMEOUT_S = 0.005  # the build's DAQ timeout (--daq-timeout-ms builds another)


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
    pwm_kernel_drops: int = 0  # datagrams the kernel dropped on the relay's full PWM socket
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
        self.pwm_in.setsockopt(socket.SOL_SOCKET, SO_RXQ_OVFL, 1)
        for opt in (getattr(socket, "SO_RCVBUFFORCE", 33), socket.SO_RCVBUF):
            try:
                self.pwm_in.setsockopt(socket.SOL_SOCKET, opt, PWM_RCVBUF)
                break
            except OSError:
                continue
        self.pwm_in.settimeout(0.1)
        self.out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.lock = threading.Lock()

    def run(self) -> None:
        """The DAQ direction; the PWM one has its own thread (run_pwm)."""
        can_to = ("127.0.0.1", self.target_can)
        while self.running:
            ready, _, _ = select.select([self.can_in], [], [], 0.1)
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

    def run_pwm(self) -> None:
        pwm_to = ("127.0.0.1", self.vwt_pwm)
        out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        while self.running:
            try:
                data, anc, _, _ = self.pwm_in.recvmsg(64, socket.CMSG_SPACE(4))
            except (TimeoutError, OSError):
                continue
            now = time.monotonic()
            out.sendto(data, pwm_to)
            for level, kind, raw in anc:
                if level == socket.SOL_SOCKET and kind == SO_RXQ_OVFL and len(raw) >= 4:
                    self.pwm_kernel_drops = struct.unpack("I", raw[:4])[0]
            if len(data) != 28:
                continue
            self.pwm_step(data, now)

    def pwm_step(self, data: bytes, now: float) -> None:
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


class Host:
    """The keyed supervising host, a process of its own (`bench/soak.py --host ...`), so the
    relay's threads cannot starve its heartbeat; killed -9 to play a host crash."""

    def __init__(self, xcp: XcpLink, preempt: str = "any") -> None:
        self.proc = subprocess.Popen(
            [sys.executable, str(Path(__file__).resolve()), "--host", str(xcp.a2l),
             str(xcp.key), str(xcp.port), xcp.transport, preempt],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=ROOT)
        assert self.proc.stdout is not None
        ready = select.select([self.proc.stdout], [], [], 60)[0]
        self.line = self.proc.stdout.readline().strip() if ready else "no answer in 60 s"
        self.ok = self.line == "keyed"

    def alive(self) -> bool:
        return self.ok and self.proc.poll() is None

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(timeout=10)

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()  # an authenticated DISCONNECT
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.kill()


@dataclass
class XcpLink:
    """The target's host link in this soak."""

    transport: str
    port: int
    key: Path
    a2l: Path
    link_timeout_ms: int

    def target_args(self) -> list[str]:
        where = f"127.0.0.1:{self.port}"
        return ["--xcp", f"tcp:{where}" if self.transport == "tcp" else where, "--key",
                str(self.key), "--allow-cmd-port-control", "--link-timeout-ms",
                str(self.link_timeout_ms)]

    def squat(self) -> socket.socket:
        """A master without the key: CONNECT (held if the link is free), never unlocks."""
        connect = struct.pack("<HH", 2, 0) + b"\xff\x00"
        if self.transport == "tcp":
            s = socket.create_connection(("127.0.0.1", self.port), timeout=1.0)
            s.sendall(connect)
        else:
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            s.sendto(connect, ("127.0.0.1", self.port))
        return s


def host_main(a2l_path: str, key_path: str, port: str, transport: str, preempt: str) -> int:
    """--host: connect (pre-empting per `preempt`), unlock, heartbeat until SIGTERM."""
    from sewt.host.link import quiet_pyxcp
    from sewt.host.xcp_client import A2l, XcpClient, read_secret

    quiet_pyxcp()
    a2l = A2l.load(a2l_path)
    a2l.port, a2l.transport = int(port), transport
    client = XcpClient(a2l, read_secret(key_path), preempt=preempt)
    try:
        client.__enter__()
        client.unlock()
    except Exception as exc:  # reported to the soak, which counts it
        print(f"host failed: {(str(exc).splitlines() or [type(exc).__name__])[0]}", flush=True)
        return 1
    print("keyed", flush=True)
    done = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: done.set())
    while not done.wait(0.5):
        pass
    client.close()
    return 0


def _wait_state(t: RunningTarget, want: str, timeout_s: float) -> dict[str, str]:
    end = time.monotonic() + timeout_s
    st: dict[str, str] = {}
    while time.monotonic() < end:
        st = t.status()
        if st.get("state") == want:
            return st
        time.sleep(0.01)
    return st


def _rearm(t: RunningTarget) -> str:
    """'' once ACTIVE, else why not (the target's last arming refusal, or its state)."""
    t.command(f"stick {STICK_RAD_S.hex()}")  # rolling: the flaps are off neutral
    t.command("ctrl 1")
    t.command("gla 1")
    st: dict[str, str] = {}
    for _ in range(20):
        st = t.status()
        if st.get("state") == "ACTIVE":
            return ""
        if st.get("state") == "FAULT":
            t.command("ack")
        else:
            t.command("arm")
        time.sleep(0.05)
    return f"{st.get('state', '?')}: reject {st.get('reject', '?')}, faults {st.get('faults', '?')}"


def _inject_xcp(t: RunningTarget, xcp: XcpLink, kind: str, host: Host) -> socket.socket | None:
    """The host-link faults; the squatter's socket is returned (closed by the caller)."""
    from sewt.host.xcp_client import send_disarm

    del t
    if kind == "xcp_flood":
        flood = "xcp-tcp" if xcp.transport == "tcp" else "xcp"
        subprocess.run([sys.executable, "-m", "sewt.host.flood", flood, "127.0.0.1",
                        str(xcp.port), str(FLOOD_S)], capture_output=True, timeout=60)
        return None
    if kind == "squatter":
        host.kill()  # the host crashes: no DISCONNECT
        return xcp.squat()
    squatter = xcp.squat()  # disarm_any: a non-master source, then DISARM without the key
    send_disarm("127.0.0.1", xcp.port, transport=xcp.transport)
    return squatter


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
            # 30 ms past the DAQ timeout of forged feed while the real one is held back
            for _ in range(int(DAQ_TIMEOUT_S * 1e3) + 25):
                s.sendto(FORGED, ("127.0.0.1", relay.target_can))
                time.sleep(0.001)
    elif kind == "flood":
        subprocess.run([sys.executable, "-m", "sewt.host.flood", "can", "127.0.0.1",
                        str(relay.target_can), str(FLOOD_S)], capture_output=True, timeout=60)
    elif kind == "daq_stop":
        stop_s = max(0.05, DAQ_TIMEOUT_S + 0.045)
        relay.drop_until = time.monotonic() + stop_s
        relay.drop_next = int(DAQ_STOP_DATAGRAMS * stop_s / 0.05)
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
    now = st.get("faults", "").split("|")  # last_faults may be an earlier injection's
    if kind == "kill":
        return killed
    if kind == "flood":  # (the crowded-out DAQ may end, safely, in DAQ_TIMEOUT)
        return "OVERRUN" not in now and "STEP_GAP" not in now
    if kind == "xcp_flood":  # and the supervising session's heartbeats got through
        return "OVERRUN" not in now and "STEP_GAP" not in now and "HOST_LINK" not in now
    if kind == "disarm_any":
        return st.get("state") == "DISARMED"
    return st.get("state") == "FAULT" and (EXPECTED | XCP_EXPECTED)[kind] in causes


def _xcp_link(transport: str | None, link_timeout_ms: int) -> XcpLink | None:
    from bench.loop import target_exe

    if transport is None:
        return None
    key = ROOT / "build" / "bench" / "soak.key"
    key.parent.mkdir(parents=True, exist_ok=True)
    key.write_text("5a" * 32 + "\n")
    if transport == "tcp":
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            s.bind(("127.0.0.1", 0))
            port = int(s.getsockname()[1])
    else:
        port = free_udp_port()
    return XcpLink(transport, port, key, target_exe().parent / "sewt-target.a2l",
                   link_timeout_ms)


def _use_daq_timeout(timeout_ms: float) -> Path:
    """A build whose DAQ messages time out after `timeout_ms` (the default layout's 5 ms
    otherwise): on a loaded VM the Python vwt stalls for longer than 5 ms. Its target."""
    global DAQ_TIMEOUT_S
    from sewt.codegen.build_target import build_target
    from sewt.codegen.config import Config
    from sewt.codegen.interfaces.can_daq import default_layout, layout_to_dict
    from sewt.codegen.pipeline import Layout, ensure_built

    DAQ_TIMEOUT_S = timeout_ms / 1e3
    root = ROOT / "build" / "bench" / f"soak_daq{timeout_ms:g}"
    root.mkdir(parents=True, exist_ok=True)
    layout = layout_to_dict(default_layout())
    for m in layout["messages"]:
        m["timeout_ms"] = timeout_ms
    (root / "layout.json").write_text(json.dumps(layout))
    cfg = Config.model_validate({"daq": {"can_layout": str(root / "layout.json")}})
    built = Layout(root)
    ensure_built(cfg, built)
    return build_target(built.gen, built.root, "cc")


def soak(minutes: float, seed: int, gap_ms: float = 50.0, watchdog_ms: int = 20,
         transport: str | None = "udp", link_timeout_ms: int = 1000,
         daq_timeout_ms: float = 5.0) -> dict[str, Any]:
    rng = random.Random(seed)
    exe = _use_daq_timeout(daq_timeout_ms) if daq_timeout_ms != 5.0 else None
    xcp = _xcp_link(transport, link_timeout_ms)
    kinds = EXPECTED | (XCP_EXPECTED if xcp is not None else {})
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
    th_pwm = threading.Thread(target=relay.run_pwm, daemon=True)
    th_pwm.start()
    # the target's PWM goes to the relay; its CAN port is the one the relay forwards to
    target_args = ["--allow-inject", "--max-step-gap-ms", f"{gap_ms:g}", "--watchdog-ms",
                   str(watchdog_ms), *(xcp.target_args() if xcp is not None else [])]

    def launch() -> RunningTarget:
        return start_target(target_args, can_port=target_can,
                            pwm_port=relay.pwm_in.getsockname()[1], duration_s=seconds + 60,
                            exe=exe)

    t = launch()
    host = Host(xcp) if xcp is not None else None
    host_starts, host_failures = int(host is not None), 0
    host_why: dict[str, int] = {}

    def new_host() -> Host:
        nonlocal host_starts, host_failures
        h = Host(xcp)  # type: ignore[arg-type]
        host_starts += 1
        if not h.ok:
            host_failures += 1
            host_why[h.line] = host_why.get(h.line, 0) + 1
        return h
    restarts = 0  # after a kill the dead target's frame count is unknown
    injected: dict[str, int] = {k: 0 for k in kinds}
    detected: dict[str, int] = {k: 0 for k in kinds}
    to_neutral: dict[str, list[float]] = {k: [] for k in kinds}
    to_report: dict[str, list[float]] = {k: [] for k in kinds}
    spontaneous: dict[str, int] = {}
    masked: dict[str, int] = {}  # injected, but the FAULT the target reported had other causes
    rearm_failures = 0
    rearm_why: dict[str, int] = {}
    start = time.monotonic()
    try:
        time.sleep(0.5)
        while time.monotonic() - start < seconds:
            if xcp is not None and host is not None and not host.alive():
                host.kill()
                host = new_host()  # pre-empts whatever holds the link
            why = _rearm(t)
            if why:
                rearm_failures += 1
                rearm_why[why] = rearm_why.get(why, 0) + 1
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
            kind = rng.choice(sorted(kinds))
            with relay.lock:
                relay.neutral_at = None
                was_neutral = relay.last_neutral
                t0 = time.monotonic()
                relay.neutral_after = t0
            squatter = None
            if kind in XCP_EXPECTED:
                assert xcp is not None and host is not None
                squatter = _inject_xcp(t, xcp, kind, host)
            else:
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
                if host is not None:
                    host.kill()  # its target is gone; the next cycle starts a new one
                st: dict[str, str] = {}
            elif kind in ("flood", "xcp_flood"):
                st = t.status()
            elif kind == "disarm_any":
                st = _wait_state(t, "DISARMED", 1.0)
            elif kind == "squatter":  # the dead host's heartbeat ages out (UDP)
                st = _wait_state(t, "FAULT", 1.0 + link_timeout_ms / 1e3)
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
            if kind == "squatter" and xcp is not None:  # the keyed host comes back: PREEMPT
                host = new_host()
            if squatter is not None:
                squatter.close()
            time.sleep(0.02)
    finally:
        if host is not None:
            host.stop()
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
        th_pwm.join(timeout=2)
    vwt_kv = dict(p.split("=", 1) for p in vwt_status.split() if "=" in p)
    summary_line = next((ln for ln in out.splitlines() if "CAN frames" in ln), "")
    if "can_frames" in final:
        target_frames: int | None = int(final["can_frames"])
    elif " CAN frames" in summary_line:  # the status did not answer: its exit statistics
        target_frames = int(summary_line.split(" CAN frames")[0].rsplit(" ", 1)[-1])
    else:
        target_frames = None

    def summary(v: list[float]) -> dict[str, float] | None:
        if not v:
            return None
        v = sorted(v)
        return {"median_ms": round(statistics.median(v), 2), "max_ms": round(v[-1], 2),
                "n": len(v)}

    return {
        "soak_minutes": minutes,
        "soak_daq_timeout_ms": daq_timeout_ms,
        "soak_seed": seed,
        "soak_faults_injected": injected,
        "soak_faults_detected": detected,
        "soak_time_to_neutral": {k: summary(v) for k, v in to_neutral.items()},
        "soak_time_to_fault_reported": {k: summary(v) for k, v in to_report.items()},
        "soak_not_detected_as_injected": masked,
        "soak_spontaneous_faults": spontaneous,
        "soak_rearm_failures": rearm_failures,
        "soak_rearm_failure_reasons": rearm_why,
        "soak_daq_frames_vwt_sent": int(vwt_kv.get("frames", "0")),
        "soak_daq_frames_relay_in": relay.daq_frames_in,
        "soak_daq_frames_forwarded": relay.daq_frames_out,
        "soak_daq_frames_target_received": target_frames,
        "soak_daq_frames_lost_relay_to_target": (
            relay.daq_frames_out - target_frames
            if restarts == 0 and target_frames is not None else None),
        "soak_target_restarts": restarts,
        "soak_vwt_samples_skipped": int(vwt_kv.get("skipped", "0")),
        "soak_pwm_datagrams": relay.pwm_datagrams,
        "soak_pwm_steps_missing": relay.pwm_steps_missing,
        "soak_pwm_steps_dropped_at_receiver": relay.pwm_kernel_drops,
        "soak_pwm_steps_lost_at_target": max(relay.pwm_steps_missing - relay.pwm_kernel_drops,
                                             0),
        "soak_pwm_write_errors": _pwm_write_errors(out),
        "soak_xcp_transport": transport or "none",
        "soak_host_starts": host_starts,
        "soak_host_failures": host_failures,
        "soak_host_failure_reasons": host_why,
        "soak_target_summary": summary_line,
    }


def _pwm_write_errors(out: str) -> int | None:
    """The target's own count (its exit statistics): a step it could not send."""
    for line in out.splitlines():
        if "PWM write errors" in line:
            return int(line.split("PWM write errors")[0].rsplit(",", 1)[-1].strip() or 0)
    return None


def main() -> int:
    if len(sys.argv) > 1 and sys.argv[1] == "--host":
        return host_main(*sys.argv[2:7])
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--max-step-gap-ms", type=float, default=50.0)
    ap.add_argument("--watchdog-ms", type=int, default=20)
    ap.add_argument("--xcp-transport", choices=("udp", "tcp"), default="udp")
    ap.add_argument("--no-xcp", action="store_true",
                    help="no host link (text port only; the XCP faults are left out)")
    ap.add_argument("--link-timeout-ms", type=int, default=1000)
    ap.add_argument("--daq-timeout-ms", type=float, default=5.0,
                    help="build the target with this DAQ timeout (default 5: the default "
                    "layout's); DAQ stop and forgery last 45 ms longer than it")
    a = ap.parse_args()
    r = soak(a.minutes, a.seed, a.max_step_gap_ms, a.watchdog_ms,
             None if a.no_xcp else a.xcp_transport, a.link_timeout_ms, a.daq_timeout_ms)
    print(json.dumps(r) if a.json else json.dumps(r, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
