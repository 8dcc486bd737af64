"""`sewt station`'s process: the supervising session, the local API for the one-shot verbs,
the live stream and the web server, started and ended in that order (the session ends last,
after disarming an armed target, as `sewt supervise` ends)."""

from __future__ import annotations

import asyncio
import contextlib
import signal
import threading
import time
from pathlib import Path

from aiohttp import web

from sewt.errors import UserError
from sewt.host.link import Session, key_of
from sewt.host.station.control import Operator, StationAgent
from sewt.host.station.hub import LiveHub
from sewt.host.station.jobs import Jobs
from sewt.host.station.server import PANEL, Station
from sewt.host.supervising import (
    AGENT_SOCKET,
    ARMED_STATES,
    AgentError,
    SupervisingSession,
    agent_alive,
    ask,
    running,
)


def take_over(path: Path) -> None:
    """A `sewt supervise` agent on `path` (started by `sewt load`) hands over: it is asked
    to quit — refused while the target is armed, since quitting would disarm it."""
    if not agent_alive(path):
        return
    pid = ask(path, {"op": "ping"}).get("pid", "?")
    with contextlib.suppress(AgentError):
        state = ask(path, {"op": "read", "name": "tm.state"})
        if state.get("ok") and float(state["value"]) in ARMED_STATES:
            raise UserError(f"the target is armed under the supervising agent (pid {pid}): "
                            "disarm first ('sewt disarm')")
    with contextlib.suppress(AgentError):
        ask(path, {"op": "quit"})
    end = time.monotonic() + 10.0
    while agent_alive(path) and time.monotonic() < end:
        time.sleep(0.05)
    if agent_alive(path):
        raise UserError(f"the supervising agent (pid {pid}) on {path} did not hand over")
    print(f"station: took over from the supervising agent (pid {pid})", flush=True)


def serve_station(root: Path, address: str, port: int, token: str, embed_token: bool,
                  key_file: Path | None = None, vwt: str = "127.0.0.1:20011") -> None:
    target = Session.load(root)
    path = (root / AGENT_SOCKET).resolve()
    take_over(path)
    session = SupervisingSession(target.a2l_model(), key_of(target, key_file))
    session.open()
    hub = LiveHub(session, PANEL)
    operator = Operator(target, session, hub)
    jobs = Jobs(root, operator, vwt)
    station = Station(operator, hub, token, embed_token, jobs)
    agent = StationAgent(path, session, hub)
    target.agent_socket = str(path)
    target.save(root)
    for sig in (signal.SIGTERM, signal.SIGINT):  # the loop below ends, then the session
        signal.signal(sig, lambda signum, frame: agent.stop.set())
    with running(agent):
        hub.start()
        operator.start()
        try:
            asyncio.run(_http(station, address, port, agent.stop, f"{target.host}:"
                              f"{target.xcp_port}", path))
        finally:
            station.pool.shutdown(wait=False, cancel_futures=True)
            jobs.close()
            operator.close()
            hub.close()  # the DAQ list ends before the session does


async def _http(station: Station, address: str, port: int, stop: threading.Event,
                target: str, api: Path) -> None:
    runner = web.AppRunner(station.app(), access_log=None)
    await runner.setup()
    site = web.TCPSite(runner, address, port)
    try:
        await site.start()
    except OSError as exc:
        await runner.cleanup()
        raise UserError(f"cannot serve on {address}:{port} ({exc.strerror or exc})") from None
    server = site._server  # aiohttp keeps the listening sockets there
    sockets = getattr(server, "sockets", None) or []
    bound = sockets[0].getsockname()[1] if sockets else port
    host = f"[{address}]" if ":" in address else address
    url = f"http://{host}:{bound}/"
    if station.embed_token:
        print(f"station: {url} (supervising {target}, local API {api})", flush=True)
    else:
        print(f"station: {url}?token={station.token} (supervising {target}, local API {api})",
              flush=True)
        print(f"station: token {station.token} (every control action needs it; without it "
              "the page is a read-only viewer)", flush=True)
    try:
        while not stop.is_set():
            await asyncio.sleep(0.2)
    finally:
        await runner.cleanup()
