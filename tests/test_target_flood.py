"""Floods on the DAQ port (65 kB datagrams) and the XCP port (datagrams packed with
GET_SEED; as root also datagrams packed with badly tagged heartbeats in the supervising
host's name, each tag an HMAC to check), from a separate sender process on loopback, against
the real free-running target flying ACTIVE: the per-step input budget counts work, so the
step keeps its schedule. The figures asserted are the target's own: no OVERRUN or STEP_GAP
fault, and the median of its TET over the flood (from its TET histogram) under 20 % of the
period: input that the budget does not bound moves the median (packed GET_SEEDs took the
mean step to 906–984 µs, forged tags without the per-datagram cut to overruns). The issue's
goal, p99 under 20 %, is a benchmark figure (bench/flood.py, against the no-flood baseline of
the same run), not asserted here: on this shared VM the tail is the hypervisor's — a CI run
had 21 of 2,032 flooded steps at ≥ 200 µs with the mode at 40–50 µs."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from slow_daq import slow_daq_config
from supervising_host import SupervisingHost

from sewt.codegen.build_target import build_target
from sewt.codegen.config import Config
from sewt.codegen.interfaces import build_interfaces
from sewt.codegen.pipeline import Layout, ensure_built
from sewt.host.flood import tet_quantile_us
from sewt.host.target_lockstep import TargetProcess, daq_frames, free_udp_port, wait_for

PERIOD_US = 1000


@pytest.fixture(scope="module")
def exe(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Config]:
    d = tmp_path_factory.mktemp("flood")
    cfg = slow_daq_config(d)  # the feeder is a Python thread
    built = Layout(d / "build")
    ensure_built(cfg, built)
    return build_target(built.gen, built.root, "cc"), cfg


def test_floods_do_not_stretch_the_step(exe: tuple[Path, Config], tmp_path: Path) -> None:
    path, cfg = exe
    key = tmp_path / "xcp.key"
    secret = bytes.fromhex("ab" * 32)
    key.write_text(secret.hex() + "\n")
    xcp_port = free_udp_port()
    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sink.bind(("127.0.0.1", 0))
    t = TargetProcess(path, f"udp:127.0.0.1:{sink.getsockname()[1]}", lockstep=False,
                      extra_args=["--xcp", f"127.0.0.1:{xcp_port}", "--key", str(key),
                                  "--allow-cmd-port-control", "--max-step-gap-ms", "1000",
                                  "--watchdog-ms", "1000"])
    t.start()
    frames = daq_frames(build_interfaces(cfg).can,
                        dict.fromkeys(["balance_mx", "acc1", "acc2", "acc3", "acc4"], 100))
    stop = threading.Event()

    def feed() -> None:
        while not stop.wait(0.001):
            assert t.bus is not None
            t.bus.send_batch(frames)

    feeder = threading.Thread(target=feed, daemon=True)
    feeder.start()
    host = SupervisingHost(xcp_port, secret).__enter__()  # the target arms only supervised
    try:
        assert wait_for(lambda: int(t.status()["can_frames"]) > 20)
        t.set_operator(0.26, 1.0, 1.0)
        t.command("arm")
        assert wait_for(lambda: t.status()["state"] == "ACTIVE"), t.status()
        floods = [("can", t.can_port), ("xcp", xcp_port)]
        if os.geteuid() == 0:  # a raw socket forges the host's source port
            floods.append(("xcp-auth", xcp_port))
        for kind, port in floods:
            before = t.status()
            subprocess.run([sys.executable, "-m", "sewt.host.flood", kind, "127.0.0.1",
                            str(port), "2", str(host.sock.getsockname()[1])], check=True,
                           capture_output=True, timeout=60)
            after = t.status()
            assert "OVERRUN" not in after["faults"] and "STEP_GAP" not in after["faults"], after
            hist = before["tet_hist"], after["tet_hist"]
            assert tet_quantile_us(*hist, 0.5) < PERIOD_US // 5, (
                kind, tet_quantile_us(*hist, 0.99), after)
        assert int(t.status()["can_foreign"]) > 0  # the DAQ flood was seen, and dropped
    finally:
        stop.set()
        feeder.join()
        host.__exit__()
        t.stop()
        sink.close()
