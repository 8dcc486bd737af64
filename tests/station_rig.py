"""A station on loopback, real processes: `sewt build` → `sewt vwt` + sewt-target (UDP PWM,
XCP) → `sewt load --no-supervise` → `sewt station --port 0`, and a headless Chromium driven by
Playwright (Debian's /usr/bin/chromium, never `playwright install`). Used by
tests/test_station_browser.py and bench/station.py.

As in tests/test_e2e_host.py, the build uses a DAQ timeout of 1 s and the target runs with
--overrun-limit 0 and 1 s step-gap/watchdog limits: the virtual wind tunnel is a Python
process that this shared VM stalls, which with the real 5 ms would (correctly) fault. For
the same reason the host-link timeout is 3 s instead of 500 ms: at load average 15-25 the
station's heartbeat thread was seen starved for over 500 ms (HOST_LINK, correctly, on the
target); the link supervision itself is tested in tests/test_host_target_xcp.py and
tests/test_xcp.py.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sewt.codegen.interfaces.can_daq import default_layout, layout_to_dict
from sewt.host.cli import main
from sewt.host.link import Session, parse_status
from sewt.host.supervising import AGENT_SOCKET, AgentClient
from sewt.host.target_lockstep import free_udp_port

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]


@dataclass
class Rig:
    root: Path
    cmd_port: int
    vwt_port: int
    vwt: subprocess.Popen[str]

    def args(self) -> list[str]:
        return ["--build-dir", str(self.root)]

    def target(self) -> dict[str, str]:
        return _ask(self.cmd_port, "status")

    def tunnel(self) -> dict[str, str]:
        return _ask(self.vwt_port, "status")

    def agent(self) -> AgentClient:
        """The local API (the station's, once it runs): reads over the station's XCP link."""
        return AgentClient(self.root / AGENT_SOCKET, Session.load(self.root).a2l_model())


def _ask(port: int, text: str) -> dict[str, str]:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.settimeout(3.0)
        sock.sendto(text.encode(), ("127.0.0.1", port))
        return parse_status(sock.recv(4096).decode())


def wait_for(cond: Any, timeout_s: float = 10.0, every_s: float = 0.05) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(every_s)
    return bool(cond())


@contextlib.contextmanager
def rig(root: Path) -> Iterator[Rig]:
    layout = layout_to_dict(default_layout())
    for m in layout["messages"]:
        m["timeout_ms"] = 1000.0
    (root / "layout.json").write_text(json.dumps(layout))
    config = root / "cfg.toml"
    config.write_text(f'[daq]\ncan_layout = "{root / "layout.json"}"\n')
    assert main(["build", "--config", str(config), "--build-dir", str(root)]) == 0
    can, pwm, ctl, cmd, xcp = (free_udp_port() for _ in range(5))
    vwt = subprocess.Popen(
        [sys.executable, "-m", "sewt.host.cli", "vwt", "--can", f"127.0.0.1:{can}",
         "--pwm-port", str(pwm), "--control-port", str(ctl), "--duration", "900",
         "--pwm-failsafe-ms", "1000"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    assert vwt.stdout is not None and "vwt ready" in vwt.stdout.readline()
    r = Rig(root, cmd, ctl, vwt)
    try:
        assert main(["load", *r.args(), "--can", f"udp:127.0.0.1:{can}", "--pwm",
                     f"udp:127.0.0.1:{pwm}", "--cmd-port", str(cmd), "--xcp-port", str(xcp),
                     "--overrun-limit", "0", "--max-step-gap-ms", "1000", "--watchdog-ms",
                     "1000", "--link-timeout-ms", "3000", "--no-rt", "--no-supervise"]) == 0
        assert wait_for(lambda: r.target()["fresh"] == "1,1")
        yield r
    finally:
        main(["load", "--stop", *r.args()])
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            sock.sendto(b"quit", ("127.0.0.1", ctl))
        try:
            vwt.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            vwt.kill()
            vwt.communicate()


@dataclass
class RunningStation:
    proc: subprocess.Popen[str]
    url: str
    token: str
    lines: list[str]


@contextlib.contextmanager
def station(r: Rig, *extra: str) -> Iterator[RunningStation]:
    """`sewt station --port 0 [extra]`; yields once it prints its URL (and token)."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "sewt.host.commands.station", "--session",
         str(r.root / "target.json"), "--port", "0", "--vwt", f"127.0.0.1:{r.vwt_port}",
         *extra], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    assert proc.stdout is not None
    lines: list[str] = []
    url = token = ""
    try:
        end = time.monotonic() + 120.0  # imports take long on a loaded machine
        while time.monotonic() < end and not (url and (token or "--bind" not in extra)):
            line = proc.stdout.readline()
            if not line:
                break
            lines.append(line)
            if m := re.match(r"station: (http://\S+?)(\?token=\S+)? \(", line):
                url = m.group(1)
            if m := re.match(r"station: token (\S+) ", line):
                token = m.group(1)
        assert url, "".join(lines)
        s = RunningStation(proc, url, token, lines)
        assert wait_for(lambda: r.agent().read("tm.step_counter") > 0, 30.0)
        yield s
    finally:
        proc.terminate()
        try:
            out, _ = proc.communicate(timeout=20)
            lines.append(out)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()


@contextlib.contextmanager
def browser(viewport: tuple[int, int] = (1600, 1000)) -> Iterator[Any]:
    """A Playwright browser context on Debian's chromium, with an empty profile."""
    from playwright.sync_api import sync_playwright

    if not os.access(CHROMIUM, os.X_OK):
        raise FileNotFoundError(f"{CHROMIUM}: install Debian's chromium (apt-get install "
                                "chromium)")
    profile = Path(tempfile.mkdtemp(prefix="sewt-chromium-"))
    try:
        with sync_playwright() as pw:
            ctx = pw.chromium.launch_persistent_context(
                str(profile), executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True,
                viewport={"width": viewport[0], "height": viewport[1]})
            try:
                yield ctx
            finally:
                ctx.close()
    finally:
        shutil.rmtree(profile, ignore_errors=True)
