"""The station's web server (aiohttp): the page, its static files, a websocket with the live
stream, and the control actions.

Every control action is a POST with the station's token (header `X-Sewt-Token`); without it,
HTTP 403 and nothing is sent to the target. On loopback (the default) the token is written
into the page the station serves (only a page from this origin can read it; the Host header
must name the loopback address, so a rebinding DNS name cannot fetch it); with `--bind` the
token is printed at start and the operator opens `http://ADDRESS:PORT/?token=…`: a page
without it is a read-only viewer.
"""

from __future__ import annotations

import asyncio
import hmac
import json
import math
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from aiohttp import web

from sewt.errors import UserError
from sewt.host.link import fault_names, state_name
from sewt.host.station.control import Operator
from sewt.host.station.hub import LiveHub
from sewt.host.supervisor_codes import FAULTS, STATES

STATIC = Path(__file__).parent / "static"
PUSH_S = 0.02  # 50 frames a second to each page
SLOW_S = 0.25  # the supervisor panel's slower part
PANEL = ["tm.step_counter", "tm.state", "tm.faults", "tm.last_faults", "tm.tet_ns",
         "tm.tet_max_ns", "tm.overruns", "tm.skipped_periods", "tm.daq_fresh",
         "tm.daq_age_steps", "tm.host_link_lost", "tm.arm_rejects", "tm.params_match",
         "phi_rad", "phi_ref_rad", "phi_cmd_rad", "p_rad_s", "phi_dot_ref_rad_s",
         "stick_roll_rate_rad_s", "ctrl_enable", "gla_enable", "mx_cmd_wt_nm", "mx_wt_nm",
         "flap1_cmd_rad", "flap2_cmd_rad", "flap3_cmd_rad", "flap4_cmd_rad", "tm.flap1_rad",
         "tm.flap2_rad", "tm.flap3_rad", "tm.flap4_rad", "host_cmd.stick_roll_rate_rad_s",
         "host_cmd.ctrl_enable", "host_cmd.gla_enable"]
LOOPBACK = {"127.0.0.1", "localhost", "[::1]", "::1"}


class Station:
    def __init__(self, operator: Operator, hub: LiveHub, token: str, embed_token: bool,
                 jobs: Any = None) -> None:
        self.op, self.hub, self.token = operator, hub, token
        self.embed_token = embed_token
        self.jobs = jobs
        self.last_action = ""
        # XCP exchanges block: they run here, not on the event loop; not asyncio's default
        # executor, which asyncio.run would wait for at exit (a read to a dead target)
        self.pool = ThreadPoolExecutor(max_workers=4, thread_name_prefix="station-xcp")

    # -- access ------------------------------------------------------------------------------------

    def _authorized(self, request: web.Request) -> bool:
        given = request.headers.get("X-Sewt-Token", "")
        return hmac.compare_digest(given.encode(), self.token.encode())

    @web.middleware
    async def host_check(self, request: web.Request, handler: Any) -> web.StreamResponse:
        """On loopback only loopback Host names: a DNS-rebinding page on another name must
        not read the page (which carries the token) or the stream."""
        if self.embed_token:
            host = request.host.rsplit(":", 1)[0] if not request.host.startswith("[") \
                else request.host.split("]")[0] + "]"
            if host not in LOOPBACK:
                return web.Response(status=403, text="station: loopback names only\n")
        response: web.StreamResponse = await handler(request)
        return response

    # -- pages -------------------------------------------------------------------------------------

    async def index(self, request: web.Request) -> web.Response:
        del request
        html = (STATIC / "index.html").read_text(encoding="utf-8")
        html = html.replace("__SEWT_TOKEN__", self.token if self.embed_token else "")
        return web.Response(text=html, content_type="text/html",
                            headers={"Cache-Control": "no-store"})

    async def info(self, request: web.Request) -> web.Response:
        del request
        a2l = self.op.client.a2l
        meas = [{"name": s.name, "unit": s.unit} for s in a2l.signals.values()
                if s.kind == "MEASUREMENT"]
        stick = a2l["cmd_stick_roll_rate_rad_s"]
        return web.json_response({
            "measurements": meas, "states": STATES, "faults": FAULTS,
            "stick_limit_rad_s": stick.hi, "token_required": True,
            "target": f"{self.op.target.host}:{self.op.target.xcp_port}"})

    async def params(self, request: web.Request) -> web.Response:
        del request
        rows = await asyncio.get_running_loop().run_in_executor(self.pool, self.op.params)
        return web.json_response({"params": rows})

    async def status(self, request: web.Request) -> web.Response:
        del request
        return web.json_response({"live": _finite(self.hub.snapshot(PANEL)),
                                  "station": self.slow()})

    def slow(self) -> dict[str, Any]:
        s = self.op.session
        v = self.hub.snapshot(["tm.state", "tm.faults", "tm.last_faults"])
        with_client = s.healthy
        text = self.op.text_status
        return {
            "state": state_name(v["tm.state"]) if "tm.state" in v else "?",
            "faults": fault_names(int(v.get("tm.faults", 0))),
            "last_faults": fault_names(int(v.get("tm.last_faults", 0))),
            "link": "supervising" if with_client else
                    (f"yielded to pid {s.yielded_to}" if s.yielded_to else "lost"),
            "heartbeats_failed": _heartbeats_failed(s),
            "daq_rate_hz": self.hub.rate_hz(),
            "daq_age_s": round(time.monotonic() - self.hub.latest_at, 3)
                         if self.hub.latest_at else None,
            "daq_error": self.hub.error,
            "fresh": text.get("fresh", ""),
            "daq_age_us": text.get("daq_age_us", ""),
            "reject": text.get("reject", ""),
            "pulse_ns": text.get("pulse_ns", ""),
            "stick_sent_rad_s": self.op.stick_sent,
            "last_action": self.last_action,
            "jobs": self.jobs.status() if self.jobs is not None else {},
        }

    # -- the live stream ---------------------------------------------------------------------------

    async def ws(self, request: web.Request) -> web.WebSocketResponse:
        ws = web.WebSocketResponse(heartbeat=10.0)
        await ws.prepare(request)
        charts: list[str] = []  # the page's chart signals (it says which)
        sender = asyncio.create_task(self._push(ws, charts))
        try:
            async for msg in ws:
                if msg.type != web.WSMsgType.TEXT:
                    continue
                try:
                    doc = json.loads(msg.data)
                except json.JSONDecodeError:
                    continue
                if doc.get("disarm"):  # the page sends it here too: no new connection
                    self.op.fire_disarm()
                if isinstance(doc.get("charts"), list):
                    charts[:] = [str(n) for n in doc["charts"] if n in self.hub.names]
                    self.hub.add(charts)
                    await ws.send_json({"t": "history", **self._history(charts, -1)})
        finally:
            sender.cancel()
        return ws

    def _history(self, names: list[str], since: int) -> dict[str, Any]:
        cols = ["tm.step_counter", *names]
        seq, rows = self.hub.since(since, cols)
        return {"seq": seq, "names": cols, "rows": _finite(rows)}

    async def _push(self, ws: web.WebSocketResponse, charts: list[str]) -> None:
        seq = self.hub.since(-1, [])[0]
        last_slow = 0.0
        last_step = None
        try:
            while not ws.closed:
                await asyncio.sleep(PUSH_S)
                live = self.hub.snapshot(PANEL)
                step = live.get("tm.step_counter")
                doc: dict[str, Any] = {"t": "live"}
                if step is not None and step == step and step != last_step:
                    last_step = step
                    doc["v"] = _finite(live)
                    h = self._history(charts, seq)
                    seq = h["seq"]
                    doc["h"] = h
                now = time.monotonic()
                if now - last_slow >= SLOW_S:
                    last_slow = now
                    doc["s"] = self.slow()
                if len(doc) > 1:
                    await ws.send_json(doc)
        except (ConnectionResetError, asyncio.CancelledError):
            pass

    # -- control -----------------------------------------------------------------------------------

    async def action(self, request: web.Request) -> web.Response:
        name = request.match_info["name"]
        if name == "disarm":  # from anyone, at once: as the target takes DISARM (docs/xcp.md)
            self.op.fire_disarm()
        elif not self._authorized(request):
            return web.json_response({"ok": False, "error": "token required"}, status=403)
        try:
            body = await request.json()
        except (json.JSONDecodeError, UnicodeDecodeError):
            body = {}
        if not isinstance(body, dict):
            body = {}
        fn = self._actions().get(name)
        if fn is None:
            return web.json_response({"ok": False, "error": f"no action {name!r}"}, status=404)
        loop = asyncio.get_running_loop()
        try:
            text = await loop.run_in_executor(self.pool, fn, body)
        except UserError as exc:
            self.last_action = f"{name}: {exc}"
            return web.json_response({"ok": False, "error": str(exc)}, status=409)
        except (KeyError, TypeError, ValueError) as exc:
            return web.json_response({"ok": False, "error": f"bad request: {exc}"}, status=400)
        self.last_action = text
        return web.json_response({"ok": True, "result": text})

    def _actions(self) -> dict[str, Any]:
        op = self.op
        acts: dict[str, Any] = {
            "disarm": lambda b: op.disarm(),
            "arm": lambda b: op.arm(),
            "ack": lambda b: op.ack(),
            "reset": lambda b: op.reset(),
            "ctrl": lambda b: op.switch("ctrl", bool(b["on"])),
            "gla": lambda b: op.switch("gla", bool(b["on"])),
            "stick": lambda b: op.stick(float(b["rad_s"]), str(b.get("page", "")),
                                        int(b.get("seq", 0))),
            "set": lambda b: op.set_param(str(b["name"]), float(b["value"])),
        }
        if self.jobs is not None:
            acts.update(self.jobs.actions())
        return acts

    def app(self) -> web.Application:
        app = web.Application(middlewares=[self.host_check])
        app.router.add_get("/", self.index)
        app.router.add_get("/api/info", self.info)
        app.router.add_get("/api/params", self.params)
        app.router.add_get("/api/status", self.status)
        app.router.add_get("/ws", self.ws)
        app.router.add_post("/api/action/{name}", self.action)
        app.router.add_static("/static/", STATIC, show_index=False)
        return app


def _heartbeats_failed(session: Any) -> int:
    with_client = getattr(session, "_client", None)
    return int(getattr(with_client, "heartbeats_failed", 0)) if with_client else 0


def _finite(obj: Any) -> Any:
    """JSON has no NaN/inf: they go as null (the page shows '—')."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_finite(v) for v in obj]
    return obj
