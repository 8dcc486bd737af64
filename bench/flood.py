#!/usr/bin/env python3
"""Floods against the free-running target flying ACTIVE (issue 10 item 14): TET p99 and
lateness with no flood, then under a 65 kB-datagram flood of the DAQ port, a packed
GET_SEED flood of the XCP port and (root: a raw socket) datagrams packed with badly tagged
heartbeats in the name of a keyed master, each from a sender process on loopback, in the
same run; the ratios against the no-flood baseline, the datagrams sent and what the target
dropped (`auth_cmds_dropped`: the datagrams cut after their 2nd authenticated command).

usage: bench/flood.py [--seconds S] [--json]      (default 5 s per phase)
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench.common import log
from bench.loop import arm, start_target
from sewt.codegen.config import Config
from sewt.codegen.interfaces import build_interfaces
from sewt.host.can_udp import UdpCanBus
from sewt.host.flood import tet_quantile_us
from sewt.host.target_lockstep import daq_frames


def _phase(t: Any, kind: str, seconds: float, src_port: int = 0) -> dict[str, Any]:
    before = t.status()
    sent = 0
    if kind == "none":
        time.sleep(seconds)
    else:
        port = t.can_port if kind == "can" else t.xcp_port
        out = subprocess.run([sys.executable, "-m", "sewt.host.flood", kind, "127.0.0.1",
                              str(port), f"{seconds:g}", str(src_port)], capture_output=True,
                             text=True, check=True, timeout=seconds + 60).stdout
        sent = int(out.strip() or 0)
    after = t.status()
    return {
        "flood": kind, "datagrams_sent": sent,
        "tet_p99_us": tet_quantile_us(before["tet_hist"], after["tet_hist"], 0.99),
        "tet_median_us": tet_quantile_us(before["tet_hist"], after["tet_hist"], 0.5),
        "steps": int(after["step"]) - int(before["step"]),
        "overruns": int(after["overruns"]) - int(before["overruns"]),
        "can_foreign_dropped": int(after["can_foreign"]) - int(before["can_foreign"]),
        "faults": after["faults"],
    }


def _master(t: Any, key: Path) -> Any:
    """The keyed, supervising master arming needs (issue 10), on the target's XCP port."""
    from bench.loop import A2L
    from sewt.host.link import quiet_pyxcp
    from sewt.host.xcp_client import A2l, XcpClient

    quiet_pyxcp()
    a2l = A2l.load(A2L)
    a2l.port, a2l.host = t.xcp_port, "127.0.0.1"
    return XcpClient(a2l, bytes.fromhex(key.read_text().strip()))


def _auth_phase(t: Any, master: Any, seconds: float) -> dict[str, Any]:
    """The forged-tag flood in the master's name."""
    names = ["xcp.auth_rejected", "xcp.auth_cmds_dropped"]
    before = master.read_many(names)
    phase = _phase(t, "xcp-auth", seconds, master.master.transport.sock.getsockname()[1])
    after = master.read_many(names)
    return phase | {k.split(".")[1]: int(after[k] - before[k]) for k in names}


def run(seconds: float = 5.0) -> dict[str, Any]:
    key = Path("/tmp/sewt-bench-flood.key")
    key.write_text("ab" * 32 + "\n")
    t = start_target(["--max-step-gap-ms", "1000", "--watchdog-ms", "1000",
                      "--overrun-limit", "0"], xcp_key=key)
    frames = daq_frames(build_interfaces(Config()).can,
                        dict.fromkeys(["balance_mx", "acc1", "acc2", "acc3", "acc4"], 100))
    bus = UdpCanBus(channel=f"127.0.0.1:{t.can_port}")
    stop = threading.Event()

    def feed() -> None:
        while not stop.wait(0.00033):
            bus.send_batch(frames)

    feeder = threading.Thread(target=feed, daemon=True)
    feeder.start()
    try:
        with _master(t, key) as master:
            master.unlock()  # supervising from here: arming needs it
            log(f"arming: {arm(t)}")
            phases = [_phase(t, kind, seconds) for kind in ("none", "can", "xcp")]
            if os.geteuid() == 0:  # the forger's raw socket
                phases.append(_auth_phase(t, master, seconds))
    finally:
        stop.set()
        feeder.join()
        bus.shutdown()
        t.stop()
    base = max(phases[0]["tet_p99_us"], 1)
    for p in phases:
        p["tet_p99_ratio"] = p["tet_p99_us"] / base
    return {"flood": phases, "period_us": 1000}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    res = run(args.seconds)
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        for p in res["flood"]:
            print(f"{p['flood']:>8}: TET p99 {p['tet_p99_us']} us ({p['tet_p99_ratio']:.2f} x "
                  f"no flood), {p['overruns']} overruns in {p['steps']} steps, "
                  f"{p['datagrams_sent']} datagrams sent, {p['can_foreign_dropped']} dropped "
                  f"as foreign, faults {p['faults']}"
                  + (f", {p['auth_rejected']} forged tags checked, {p['auth_cmds_dropped']} "
                     "datagrams cut" if "auth_rejected" in p else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
