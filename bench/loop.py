"""Loop timing of the free-running sewt-target at 1 kHz against cyclictest, same machine, same
time: wake-up latency (mean, p99, max), period jitter and TET as a fraction of the period,
with DAQ frames flowing, without and with an XCP DAQ stream of every measurement.

Also the helpers the other target benchmarks share (bench/daq.py, bench/latency.py): the
C tools in bench/c, starting the target, parsing its exit statistics.
"""

from __future__ import annotations

import re
import shutil
import socket
import subprocess
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bench.common import BENCH_BUILD, ROOT, log
from sewt.host.target_lockstep import free_udp_port

# The benchmarks' own default-setup build: build/ is shared with other work and may hold
# another configuration at any time.
TARGET_ROOT = BENCH_BUILD / "target"
TARGET = TARGET_ROOT / "sewt-target"
A2L = TARGET_ROOT / "sewt-target.a2l"
GEN = TARGET_ROOT / "gen"
PERIOD_US = 1000.0
DAQ_RATE = 6000  # both messages at 3 kHz, the default layout's rate
C_FLAGS = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-D_DEFAULT_SOURCE"]


def c_tool(name: str, extra: list[str] | None = None) -> Path:
    """Compile bench/c/NAME.c (a load generator or probe, not generated code) once per run."""
    exe = BENCH_BUILD / name
    src = ROOT / "bench" / "c" / f"{name}.c"
    exe.parent.mkdir(parents=True, exist_ok=True)
    if not exe.is_file() or exe.stat().st_mtime < src.stat().st_mtime:
        subprocess.run(["cc", *C_FLAGS, str(src), "-o", str(exe), *(extra or [])], check=True)
    return exe


_built: dict[str, Path] = {}


def target_exe(design_file: str | None = None) -> Path:
    """sewt-target of the default setup in build/bench/target (with `design_file`: that inner
    loop, in build/bench/target-DESIGN), (re)built once per run (both steps are skipped
    when nothing changed)."""
    key = design_file or ""
    if key not in _built:
        from sewt.codegen.build_target import build_target
        from sewt.codegen.config import Config, InnerLoop
        from sewt.codegen.pipeline import Layout, ensure_built

        cfg = Config() if design_file is None else Config(
            inner_loop=InnerLoop(design_file=design_file))
        layout = Layout(TARGET_ROOT if design_file is None
                        else BENCH_BUILD / f"target-{design_file}")
        ensure_built(cfg, layout)
        _built[key] = build_target(layout.gen, layout.root, "cc")
    return _built[key]


# ----------------------------------------------------------------------------- statistics

_SERIES = re.compile(r"^(?P<name>TET|wake latency|period jitter) \[us\]: n=(?P<n>\d+) "
                     r"min=(?P<min>-?[\d.]+) mean=(?P<mean>-?[\d.]+) max=(?P<max>-?[\d.]+) "
                     r"std=(?P<std>[\d.]+)", re.M)
_HIST = re.compile(r"^(?P<name>TET|wake latency|period jitter) histogram \[us\]:(?P<bins>.*)$",
                   re.M)
_PCT = re.compile(r"^(?P<name>TET|wake latency|period jitter) percentiles \[us\]: "
                  r"p50=(?P<p50>[\d.]+) p99=(?P<p99>[\d.]+) p99\.9=(?P<p999>[\d.]+)", re.M)
_BIN = re.compile(r"(>=)?(-?[\d.]+)(?:-(-?[\d.]+))?:(\d+)")
_SUMMARY = re.compile(r"(\d+) steps, (\d+) overruns \(max (\d+) consecutive\), (\d+) periods "
                      r"skipped.*?(\d+) CAN frames")


@dataclass
class Series:
    n: int
    min: float
    mean: float
    max: float
    std: float
    bins: list[tuple[float, float | None, int]] = field(default_factory=list)  # lo, hi, count
    # the target's own percentiles (target_c/rt_stats.c: exact to 1 us below 1.024 ms)
    exact: dict[float, float] = field(default_factory=dict)

    def percentile(self, q: float) -> tuple[float, bool]:
        """Quantile q: the target's exact figure when it printed one, else the upper edge of
        the coarse histogram bin holding it; (value, exact-bin?) — False when q falls in the
        open last bin (then the value is that bin's lower edge, a bound)."""
        if q in self.exact:
            return self.exact[q], True
        total = sum(c for _, _, c in self.bins)
        if total == 0:
            return float("nan"), False
        acc = 0
        for lo, hi, c in self.bins:
            acc += c
            if acc >= q * total:
                return (hi, True) if hi is not None else (lo, False)
        return self.max, True


def parse_target_stats(text: str) -> dict[str, Any]:
    """The statistics sewt-target prints at exit. Tolerant: unknown lines are ignored and a
    missing series is simply absent."""
    out: dict[str, Any] = {}
    for m in _SERIES.finditer(text):
        out[m["name"]] = Series(int(m["n"]), float(m["min"]), float(m["mean"]),
                                float(m["max"]), float(m["std"]))
    for m in _HIST.finditer(text):
        bins = []
        for b in _BIN.finditer(m["bins"]):
            lo = float(b[2])
            bins.append((lo, None if b[1] else float(b[3]) if b[3] else None, int(b[4])))
        if m["name"] in out:
            out[m["name"]].bins = bins
    for m in _PCT.finditer(text):
        if m["name"] in out:
            out[m["name"]].exact = {0.5: float(m["p50"]), 0.99: float(m["p99"]),
                                    0.999: float(m["p999"])}
    s = _SUMMARY.search(text)
    if s:
        out.update(steps=int(s[1]), overruns=int(s[2]), max_consecutive=int(s[3]),
                   skipped=int(s[4]), can_frames=int(s[5]))
    return out


def parse_cyclictest(text: str) -> dict[str, float]:
    """`cyclictest -q -h N` output: min/avg/max and p99 from the 1 µs histogram (overflows
    counted above the histogram)."""
    def field_(name: str) -> float:
        m = re.search(rf"# {name} Latencies:\s*(\d+)", text)
        return float(m[1]) if m else float("nan")

    hist = [(int(a), int(b)) for a, b in re.findall(r"^(\d{6}) (\d+)$", text, re.M)]
    over = re.search(r"# Histogram Overflows:\s*(\d+)", text)
    overflow = int(over[1]) if over else 0
    total = sum(c for _, c in hist) + overflow
    p99 = float("nan")
    acc = 0
    for us, c in hist:
        acc += c
        if total and acc >= 0.99 * total:
            p99 = float(us)
            break
    else:
        if hist:
            p99 = float(hist[-1][0] + 1)  # in the overflow: a lower bound
    return {"min_us": field_("Min"), "mean_us": field_("Avg"), "max_us": field_("Max"),
            "p99_us": p99, "samples": float(total)}


# -------------------------------------------------------------------------------- target

@dataclass
class RunningTarget:
    proc: subprocess.Popen[str]
    can_port: int
    cmd_port: int
    xcp_port: int | None
    pwm_sock: socket.socket

    def command(self, text: str) -> None:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.sendto(text.encode(), ("127.0.0.1", self.cmd_port))

    def ask(self, text: str, timeout_s: float = 2.0) -> str:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.settimeout(timeout_s)
            s.sendto(text.encode(), ("127.0.0.1", self.cmd_port))
            try:
                return s.recv(4096).decode()
            except TimeoutError:
                return ""

    def status(self) -> dict[str, str]:
        return dict(p.split("=", 1) for p in self.ask("status").split() if "=" in p)

    def stop(self, timeout_s: float = 10.0) -> str:
        """quit → flaps neutral, statistics; everything it printed."""
        try:
            self.command("quit")
            out = self.proc.communicate(timeout=timeout_s)[0]
        except subprocess.TimeoutExpired:
            self.proc.kill()
            out = self.proc.communicate()[0]
        self.pwm_sock.close()
        return out


def start_target(extra: list[str] | None = None, xcp_key: Path | None = None,
                 pwm_sock: socket.socket | None = None, can_port: int | None = None,
                 pwm_port: int | None = None, duration_s: float = 600.0,
                 exe: Path | None = None) -> RunningTarget:
    """Free-running target on loopback ports, PWM over UDP into a socket bound here (so the
    PWM reader exists before the first write) unless `pwm_port` names another reader,
    bounded by --duration."""
    if pwm_sock is None:
        pwm_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        pwm_sock.bind(("127.0.0.1", 0))
    pwm_port = pwm_port or pwm_sock.getsockname()[1]
    can_port = can_port or free_udp_port()
    cmd_port = free_udp_port()
    args = [str(exe or target_exe()), "--can", f"udp:127.0.0.1:{can_port}", "--pwm",
            f"udp:127.0.0.1:{pwm_port}", "--cmd", f"127.0.0.1:{cmd_port}", "--duration",
            f"{duration_s:g}", *(extra or [])]
    xcp_port = None
    if xcp_key is not None:
        xcp_port = free_udp_port()
        args += ["--xcp", f"127.0.0.1:{xcp_port}", "--key", str(xcp_key),
                 "--allow-cmd-port-control"]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    assert proc.stdout is not None
    first = proc.stdout.readline()
    for _ in range(20):  # warnings, and the watchdog's lines on a loaded machine, come first
        if "ready" in first or not first:
            break
        log(first.strip())
        first = proc.stdout.readline()
    if "ready" not in first:
        rest = proc.communicate(timeout=5)[0]
        raise RuntimeError(f"sewt-target did not start: {first}{rest}")
    return RunningTarget(proc, can_port, cmd_port, xcp_port, pwm_sock)


def arm(t: RunningTarget, timeout_s: float = 3.0) -> str:
    """ctrl 1 and arm until ACTIVE (DAQ must be fresh); the state reached, with the reason
    of the last refusal if it never got there."""
    t.command("ctrl 1")
    end = time.monotonic() + timeout_s
    st: dict[str, str] = {}
    while time.monotonic() < end:
        t.command("arm")
        time.sleep(0.05)
        st = t.status()
        if st.get("state") == "ACTIVE":
            return "ACTIVE"
        if st.get("state") == "FAULT":
            t.command("ack")
    return f"{st.get('state', '?')}(reject {st.get('reject', '?')}, faults {st.get('faults', '?')})"


def has_xcp() -> bool:
    res = subprocess.run([str(target_exe()), "--help"], capture_output=True, text=True)
    return "--xcp" in res.stdout


# ---------------------------------------------------------------------------- benchmark

def _xcp_stream(port: int, seconds: float, result: dict[str, Any],
                secret: bytes | None = None) -> None:
    """An XCP DAQ list of every measurement on the 1 kHz event, counted and dropped (the
    DAQ resource is behind seed & key: `secret` unlocks it)."""
    try:
        from sewt.host.link import quiet_pyxcp
        from sewt.host.recording import measurements, record
        from sewt.host.xcp_client import A2l, XcpClient

        quiet_pyxcp()
        a2l = A2l.load(A2L)
        a2l.port, a2l.host = port, "127.0.0.1"
        with XcpClient(a2l, secret) as client:
            names = measurements(client)
            rec = record(client, names, seconds, keep=False)
        result.update(signals=len(names), samples=int(rec.meta["samples"]),
                      gaps=int(rec.meta["gaps"]), lost=int(rec.meta["lost"]))
    except Exception as exc:  # a benchmark reports what failed, it does not stop the run
        result["error"] = f"{type(exc).__name__}: {exc}"


def phase(seconds: float, xcp: bool) -> dict[str, Any]:
    """One measurement: target ACTIVE with DAQ frames at the layout's rate, cyclictest at the
    same priority alongside for the same time, optionally an XCP DAQ stream."""
    sender = c_tool("can_sender")
    with tempfile.TemporaryDirectory(prefix="sewt-bench-") as tmp:
        key = None
        if xcp:
            key = Path(tmp) / "xcp.key"
            key.write_text("ab" * 32)
        t = start_target(xcp_key=key)
        xcp_result: dict[str, Any] = {}
        try:
            feed = subprocess.Popen([str(sender), str(t.can_port), str(DAQ_RATE),
                                     str(seconds + 3), "2"], stdout=subprocess.PIPE, text=True)
            thread = None
            if xcp and t.xcp_port is not None:  # master first: the link is supervised once armed
                secret = bytes.fromhex(key.read_text().strip()) if key is not None else None
                thread = threading.Thread(target=_xcp_stream,
                                          args=(t.xcp_port, seconds, xcp_result, secret))
                thread.start()
                time.sleep(0.5)
            state = arm(t)
            cyc = subprocess.run(["cyclictest", "-m", "-p80", "-i1000", f"-D{int(seconds)}", "-q",
                                  "-h", "2000"], capture_output=True, text=True,
                                 timeout=seconds + 30)
            if thread is not None:
                thread.join(timeout=seconds + 30)
            end = t.status()
            end_state = (f"{end.get('state', '?')} (faults {end.get('faults', '?')}, "
                         f"{end.get('fault_count', '?')} faults seen)")
        finally:
            out = t.stop()
            feed.kill()
            sent = feed.communicate()[0]
    stats = parse_target_stats(out)
    return {"target": stats, "cyclictest": parse_cyclictest(cyc.stdout), "xcp": xcp_result,
            "state": f"{state}->{end_state}", "feeder": sent.strip()}


def _summary(p: dict[str, Any], tag: str) -> dict[str, Any]:
    st, cy = p["target"], p["cyclictest"]
    wl, tet, jit = st.get("wake latency"), st.get("TET"), st.get("period jitter")
    out: dict[str, Any] = {}
    if wl is None or tet is None:
        return {f"loop_error{tag}": "target printed no statistics"}
    p99, exact = wl.percentile(0.99)
    tet99, _ = tet.percentile(0.99)
    out.update({
        f"loop_latency_max_us{tag}": wl.max,
        f"loop_latency_mean_us{tag}": wl.mean,
        f"loop_latency_p99_us{tag}": p99 if exact else f">={p99:.0f}",
        f"cyclictest_max_us{tag}": cy["max_us"],
        f"cyclictest_mean_us{tag}": cy["mean_us"],
        f"cyclictest_p99_us{tag}": cy["p99_us"],
        f"latency_ratio{tag}": round(wl.max / cy["max_us"], 3) if cy["max_us"] else None,
        f"latency_mean_ratio{tag}": round(wl.mean / cy["mean_us"], 3) if cy["mean_us"] else None,
        f"latency_p99_ratio{tag}": (round(p99 / cy["p99_us"], 3)
                                    if exact and cy["p99_us"] == cy["p99_us"] and cy["p99_us"]
                                    else None),
        f"loop_latency_p50_us{tag}": wl.percentile(0.5)[0],
        f"loop_latency_p999_us{tag}": wl.percentile(0.999)[0],
        f"loop_jitter_std_us{tag}": jit.std if jit else None,
        f"loop_jitter_max_us{tag}": jit.max if jit else None,
        f"loop_tet_max_us{tag}": tet.max,
        f"loop_tet_mean_us{tag}": tet.mean,
        f"loop_tet_p99_us{tag}": tet99,
        f"loop_steps{tag}": st.get("steps"),
        f"loop_overruns{tag}": st.get("overruns"),
        f"loop_skipped{tag}": st.get("skipped"),
        f"loop_state{tag}": p["state"],
    })
    return out


# What each factor costs: bench/c/wake_probe.c (the target's rt_clock/rt_loop/rt_stats), one
# factor changed at a time, each run beside its own cyclictest.
# name: (slack_ns, fifo, mlock, work_kb, poll_before, fault)
BREAKDOWN = {
    "as_target": (1, 1, 1, 64, 0, 0),
    "slack_default_fifo": (-1, 1, 1, 64, 0, 0),
    "normal_task_slack_default": (-1, 0, 1, 64, 0, 0),
    "normal_task_slack_1ns": (1, 0, 1, 64, 0, 0),
    "poll_before_timestamp": (1, 1, 1, 64, 1, 0),
    "page_fault_per_step": (1, 1, 0, 64, 0, 1),
    "no_mlock": (1, 1, 0, 64, 0, 0),
    "cache_footprint_1mb": (1, 1, 1, 1024, 0, 0),
}


def _wake_probe() -> Path:
    exe = BENCH_BUILD / "wake_probe"
    srcs = [ROOT / "bench" / "c" / "wake_probe.c",
            *(ROOT / "target_c" / f"{n}.c" for n in ("rt_clock", "rt_loop", "rt_stats"))]
    exe.parent.mkdir(parents=True, exist_ok=True)
    if not exe.is_file() or exe.stat().st_mtime < max(s.stat().st_mtime for s in srcs):
        subprocess.run(["cc", *C_FLAGS, f"-I{ROOT / 'target_c'}", *map(str, srcs), "-o",
                        str(exe), "-lm"], check=True)
    return exe


def latency_breakdown(seconds: float = 5.0) -> dict[str, Any]:
    """Each variant's mean / p99 wake-up latency and its ratio to cyclictest's in the same
    window."""
    exe = _wake_probe()
    rows: dict[str, Any] = {}
    for name, args in BREAKDOWN.items():
        probe = subprocess.Popen([str(exe), f"{seconds:g}", *map(str, args)],
                                 stdout=subprocess.PIPE, text=True)
        cyc = subprocess.run(["cyclictest", "-m", "-p80", "-i1000", f"-D{int(seconds)}", "-q",
                              "-h", "2000"], capture_output=True, text=True,
                             timeout=seconds + 30)
        out = probe.communicate(timeout=seconds + 30)[0]
        kv = {k: v for k, v in (p.split("=", 1) for p in out.split() if "=" in p)}
        cy = parse_cyclictest(cyc.stdout)
        mean, p99 = float(kv.get("mean_us", "nan")), float(kv.get("p99_us", "nan"))
        rows[name] = {"mean_us": mean, "p99_us": p99, "max_us": float(kv.get("max_us", "nan")),
                      "slack_ns": int(kv.get("slack_ns", "-1")),
                      "cyclictest_mean_us": cy["mean_us"], "cyclictest_p99_us": cy["p99_us"],
                      "mean_ratio": round(mean / cy["mean_us"], 3) if cy["mean_us"] else None,
                      "p99_ratio": round(p99 / cy["p99_us"], 3) if cy["p99_us"] else None}
        log(f"latency breakdown: {name}: mean {mean:.1f} us (cyclictest {cy['mean_us']:.0f}), "
            f"p99 {p99:.0f} us (cyclictest {cy['p99_us']:.0f})")
    return rows


def run(seconds: float = 20.0) -> dict[str, Any]:
    if shutil.which("cyclictest") is None:
        log("loop: cyclictest not found (apt-get install -y rt-tests): skipped")
        return {"loop_error": "cyclictest not installed"}
    log(f"loop: {seconds:.0f} s target + DAQ at {DAQ_RATE} frames/s beside cyclictest")
    plain = phase(seconds, xcp=False)
    result = _summary(plain, "")
    xcp = has_xcp()
    if xcp:
        log(f"loop: {seconds:.0f} s again with an XCP DAQ stream of every measurement")
        with_xcp = phase(seconds, xcp=True)
        result.update(_summary(with_xcp, "_xcp"))
        x = with_xcp["xcp"]
        result["xcp_daq"] = x
        tet = with_xcp["target"].get("TET")
    else:
        result["loop_xcp"] = "sewt-target has no --xcp: measured without an XCP stream only"
        tet = plain["target"].get("TET")
    if tet is not None:
        result["loop_tet_fraction"] = round(tet.max / PERIOD_US, 4)
        result["loop_tet_mean_fraction"] = round(tet.mean / PERIOD_US, 5)
        result["loop_tet_conditions"] = ("ACTIVE, DAQ 6000 frames/s" +
                                         (", XCP DAQ of every measurement" if xcp else ""))
    result["latency_breakdown"] = latency_breakdown()
    result["loop_method"] = (f"{seconds:.0f} s per phase, SCHED_FIFO 80 + mlockall for both; "
                             "cyclictest -m -p80 -i1000 runs at the same time as the target; "
                             "target percentiles exact to 1 us (target_c/rt_stats.c), "
                             "cyclictest's from its 1 us histogram; latency_breakdown: "
                             "bench/c/wake_probe.c, one factor at a time, 5 s each beside "
                             "its own cyclictest")
    return result


if __name__ == "__main__":
    import json
    import sys

    print(json.dumps(run(float(sys.argv[1]) if len(sys.argv) > 1 else 20.0), indent=1))
