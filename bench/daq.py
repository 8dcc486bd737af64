"""DAQ ingest through the UDP CAN transport and decode cost per frame.

Ingest: a C feeder (bench/c/can_sender.c) sends the default layout's two messages to a
free-running sewt-target at rising rates, 3 s each; the target's `can_frames` counter
(status) says how many it took. The highest rate with 0 frames lost is reported, for one
frame per datagram and for batched datagrams, with which side limited it: the feeder
(it could not reach the rate asked) or the target (frames lost). Divided by 9,000 frames/s,
the top of the classic-CAN 1 Mbit/s range (8-byte frames, ≈ 111 bits without stuffing):
the smaller, conservative multiple.

Decode: the generated decoder (`sewt_can_daq_receive`) against cantools' `generate_c_source`
for the DBC that `sewt dbc export` writes, both in one C harness with the pinned flags.
"""

from __future__ import annotations

import subprocess
import sys
import time
from typing import Any

from bench.common import BENCH_BUILD, ROOT, log
from bench.loop import GEN, c_tool, start_target, target_exe
from sewt.codegen.build import PINNED_CFLAGS

BUS_FRAMES_PER_S = 9000.0
RATES = [9000 * 2**k for k in range(10)]  # 9,000 ... 4,608,000 frames/s
BATCHES = [1, 16]


def _kv(text: str) -> dict[str, float]:
    return {k: float(v) for k, v in (p.split("=", 1) for p in text.split() if "=" in p)}


def sender_ceiling(per: int, seconds: float = 1.0) -> float:
    """Frames/s the feeder alone reaches, unpaced, into a socket nobody reads."""
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sink:
        sink.bind(("127.0.0.1", 0))
        res = subprocess.run([str(c_tool("can_sender")), str(sink.getsockname()[1]), "0",
                              str(seconds), str(per)], capture_output=True, text=True,
                             timeout=seconds + 10)
    kv = _kv(res.stdout)
    return kv["sent_frames"] / kv["elapsed_s"]


def ingest(per: int, seconds: float = 3.0, budget_s: float = 75.0) -> dict[str, Any]:
    sender = c_tool("can_sender")
    t = start_target()
    rows = []
    best = 0.0
    limit = "not reached"
    deadline = time.monotonic() + budget_s
    def attempt_rate(rate: int) -> str:
        """'ok', 'target' (frames lost) or 'feeder' (rate not reached), best of two runs (a
        VM stall of ~0.1 s can overflow any socket buffer once)."""
        verdicts = []
        for attempt in (1, 2):
            before = int(t.status().get("can_frames", "0"))
            res = subprocess.run([str(sender), str(t.can_port), str(rate), str(seconds),
                                  str(per)], capture_output=True, text=True,
                                 timeout=seconds + 10)
            time.sleep(0.2)  # the target drains what is queued
            after = int(t.status().get("can_frames", "0"))
            kv = _kv(res.stdout)
            achieved = kv["sent_frames"] / kv["elapsed_s"]
            lost = int(kv["sent_frames"]) - (after - before)
            rows.append({"rate": rate, "per_datagram": per, "attempt": attempt,
                         "sent_per_s": round(achieved), "lost": lost,
                         "send_errors": int(kv["send_errors"])})
            log(f"daq ingest: {per}/datagram, asked {rate}/s, sent {achieved:.0f}/s, "
                f"lost {lost}")
            verdict = "target" if lost else "feeder" if achieved < 0.97 * rate else "ok"
            if verdict == "ok":
                nonlocal best
                best = max(best, achieved)
                return "ok"
            verdicts.append(verdict)
        return "target" if "target" in verdicts else "feeder"

    try:
        passed = 0
        for rate in RATES:
            if time.monotonic() > deadline:
                limit = "time budget"
                break
            verdict = attempt_rate(rate)
            if verdict == "ok":
                passed = rate
                continue
            limit = ("target (frames lost)" if verdict == "target"
                     else "feeder (could not send the rate asked)")
            if passed and time.monotonic() < deadline:
                attempt_rate((passed + rate) // 2)  # one refinement step
            break
    finally:
        out = t.stop()
    bad = [ln for ln in out.splitlines() if "CAN frames" in ln]
    return {"per_datagram": per, "best_frames_per_s": round(best), "limited_by": limit,
            "rows": rows, "target_summary": bad[0] if bad else ""}


def decode_cost() -> dict[str, Any]:
    target_exe()  # the default setup's generated code, in build/bench/target/gen
    gen = GEN
    work = BENCH_BUILD / "cantools"
    work.mkdir(parents=True, exist_ok=True)
    dbc = work / "sewt_daq.dbc"
    subprocess.run([sys.executable, "-c", "from sewt.host.cli import main; main()", "dbc",
                    "export", str(dbc)], check=True, capture_output=True, cwd=work)
    subprocess.run([sys.executable, "-m", "cantools", "generate_c_source", str(dbc), "-o",
                    str(work)], check=True, capture_output=True)
    exe = BENCH_BUILD / "decode_bench"
    subprocess.run(["cc", *PINNED_CFLAGS, f"-I{gen}", f"-I{work}",
                    str(ROOT / "bench" / "c" / "decode_bench.c"), str(gen / "sewt_can_daq.c"),
                    str(work / "sewt_daq.c"), "-o", str(exe), "-lm"], check=True)
    runs = [subprocess.run([str(exe), "4096", "2000"], capture_output=True, text=True,
                           check=True).stdout.split() for _ in range(3)]
    sewt_ns = min(float(r[0]) for r in runs)
    ct_ns = min(float(r[1]) for r in runs)
    unpack_ns = min(float(r[2]) for r in runs)
    return {
        "decode_ns_per_frame": round(sewt_ns, 2),
        "cantools_decode_ns_per_frame": round(ct_ns, 2),
        "cantools_unpack_only_ns_per_frame": round(unpack_ns, 2),
        "decode_ratio_vs_cantools": round(sewt_ns / ct_ns, 2),
        "decode_method": ("sewt: sewt_can_daq_receive (id dispatch, DLC check, unpack, raw "
                          "range check, sum for the step mean); cantools: id dispatch, "
                          "_unpack, per signal _is_in_range + _decode; 4096 frames of the "
                          "default layout alternating, best of 5x3, pinned flags"),
    }


def run() -> dict[str, Any]:
    result: dict[str, Any] = {}
    log("daq: decode cost, generated decoder vs cantools")
    result.update(decode_cost())
    configs = {}
    for per in BATCHES:
        ceiling = sender_ceiling(per)
        log(f"daq: feeder ceiling {ceiling:.0f} frames/s at {per} frame(s)/datagram")
        r = ingest(per)
        r["feeder_ceiling_frames_per_s"] = round(ceiling)
        configs[str(per)] = r
    best_key = max(configs, key=lambda k: configs[k]["best_frames_per_s"])
    best = configs[best_key]
    result.update({
        "daq_frames_per_s": best["best_frames_per_s"],
        "daq_bus_multiple": round(best["best_frames_per_s"] / BUS_FRAMES_PER_S, 1),
        "daq_frames_per_s_1_per_datagram": configs["1"]["best_frames_per_s"],
        "daq_limited_by": {k: v["limited_by"] for k, v in configs.items()},
        "daq_ingest": configs,
        "daq_method": (f"0 lost over 3 s at the rate (one retry), {best_key} frame(s) per "
                       f"datagram; bus multiple = frames/s / {BUS_FRAMES_PER_S:.0f} "
                       "(classic CAN 1 Mbit/s, 8-byte frames, upper end of 7,500-9,000)"),
    })
    return result


if __name__ == "__main__":
    import json

    print(json.dumps(run(), indent=1))
