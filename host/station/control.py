"""What the station does on the target: the operator's actions, through the supervising
session (the same requests as the one-shot verbs, host/commands/operate.py), and the
session served to the one-shot verbs with the DAQ coming from the station's live stream.

Only this process holds the key: the web page asks for an action by name, the session
signs it (seed & key, then the per-session MAC).
"""

from __future__ import annotations

import contextlib
import math
import socket
import struct
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from sewt.errors import UserError
from sewt.host.link import (
    DEG,
    Session,
    arm_refusal,
    bump,
    command_port,
    fault_names,
    parse_status,
    read,
    state_name,
    wait_state,
    write,
)
from sewt.host.station.hub import LiveHub
from sewt.host.supervising import AgentServer, SupervisingSession
from sewt.host.xcp_client import CMD_USER, USER_DISARM, A2l, DaqStream, send_disarm

STICK = "cmd_stick_roll_rate_rad_s"
STICK_HOLD_S = 1.0  # a page that stops refreshing a deflected stick lost it: back to zero
TEXT_STATUS_S = 0.25


class StationClient:
    """What `record()` and the scenario logic use of an XcpClient, served by the station:
    reads and signed writes through the supervising session, DAQ from the live stream."""

    keyed = True

    def __init__(self, session: SupervisingSession, hub: LiveHub) -> None:
        self.session, self.hub = session, hub
        self.a2l: A2l = session.a2l

    def read(self, name: str) -> float:
        return self.session.read(name)

    def write(self, name: str, value: float) -> None:
        self.session.write(name, value, checked=True)

    def write_unchecked(self, name: str, value: float) -> None:
        self.session.write(name, value, checked=False)

    def calibration_locked(self) -> bool:
        return self.session.locked()

    def status(self) -> None:
        """Keep-alive of a long DAQ: the session's heartbeat does the real work."""

    def start_daq(self, names: list[str], event: str | None = None) -> DaqStream:
        del event
        return self.hub.subscribe(list(names))

    def stop_daq(self, stream: DaqStream) -> None:
        self.hub.unsubscribe(stream)


class StationAgent(AgentServer):
    """The local API of `sewt supervise`, served by the station: the one-shot verbs keep
    working while it runs; their DAQ comes from the station's live stream."""

    def __init__(self, path: Path, session: SupervisingSession, hub: LiveHub) -> None:
        super().__init__(path, session)
        self.hub = hub

    @contextlib.contextmanager
    def daq_stream(self, names: list[str]) -> Iterator[DaqStream]:
        stream = self.hub.subscribe(names)
        try:
            yield stream
        finally:
            self.hub.unsubscribe(stream)


class Operator:
    """The actions the page may ask for; each returns a short result for the page."""

    def __init__(self, target: Session, session: SupervisingSession, hub: LiveHub) -> None:
        self.target = target
        self.client = StationClient(session, hub)
        self.session, self.hub = session, hub
        self.stick_sent = 0.0  # rad/s, what the station last wrote
        self._stick_seq: dict[str, int] = {}  # newest request number by page
        self._stick_at = 0.0
        self._lock = threading.Lock()
        self.text_status: dict[str, str] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._watch, name="station-watch", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)

    def _watch(self) -> None:
        """Stick dead-man, and the target's text-port status (per-message DAQ freshness, the
        reason of a refused arm: not in the A2L) for a local target."""
        last_text = 0.0
        while not self._stop.wait(0.1):
            now = time.monotonic()
            if self.stick_sent != 0.0 and now - self._stick_at > STICK_HOLD_S:
                with contextlib.suppress(Exception):
                    self.stick(0.0)
            if now - last_text >= TEXT_STATUS_S:
                last_text = now
                line = command_port(self.target, "status", 0.5)
                self.text_status = parse_status(line) if line else {}

    # -- actions -----------------------------------------------------------------------------------

    def fire_disarm(self) -> None:
        """One DISARM datagram now, unacknowledged: called on the event loop the moment a
        request arrives (disarm() then sends the acknowledged one)."""
        packet = bytes([CMD_USER, USER_DISARM])
        with contextlib.suppress(OSError), socket.socket(socket.AF_INET,
                                                         socket.SOCK_DGRAM) as sock:
            sock.sendto(struct.pack("<HH", len(packet), 0) + packet,
                        (self.target.host, self.target.xcp_port))

    def disarm(self) -> str:
        """DISARM from any source first (the fastest way, no MAC to compute, no lock to
        wait for), then the stick back to zero."""
        if not send_disarm(self.target.host, self.target.xcp_port, timeout_s=0.5):
            raise UserError("no answer to DISARM from the target")
        with contextlib.suppress(Exception):
            self.stick(0.0)
        return "disarm sent"

    def arm(self) -> str:
        c = self.client
        before = state_name(read(c, "tm.state"))
        if before in ("ARMED", "ACTIVE"):
            return f"arm: {before} already"
        rejects = read(c, "tm.arm_rejects")
        bump(c, "cmd_arm_count")
        state = wait_state(c, {"ARMED", "ACTIVE"}, 0.5)
        if state not in ("ARMED", "ACTIVE"):
            time.sleep(0.05)
            why = state
            if read(c, "tm.arm_rejects") > rejects:
                line = command_port(self.target, "status")
                why = arm_refusal(parse_status(line)) if line else "?"
            raise UserError(f"arm refused ({before}): {why}")
        return f"arm: {before} -> {state}"

    def ack(self) -> str:
        c = self.client
        before = state_name(read(c, "tm.state"))
        if before != "FAULT":
            return f"ack: {before} (no fault to acknowledge)"
        bump(c, "cmd_ack_count")
        state = wait_state(c, {"DISARMED"}, 0.5)
        if state != "DISARMED":
            raise UserError(f"ack refused ({state}): fault cause still present "
                            f"({fault_names(int(read(c, 'tm.faults')))})")
        return f"ack: {before} -> {state}"

    def reset(self) -> str:
        c = self.client
        before = state_name(read(c, "tm.state"))
        if before != "DISARMED":
            raise UserError(f"reset refused ({before}): only while DISARMED")
        bump(c, "cmd_reset_count")
        return "reset: model states to their initial values"

    def switch(self, which: str, on: bool) -> str:
        name = {"ctrl": "cmd_ctrl_enable", "gla": "cmd_gla_enable"}.get(which)
        if name is None:
            raise UserError(f"no switch {which!r} (ctrl, gla)")
        write(self.client, name, 1.0 if on else 0.0)
        return f"{which} {'on' if on else 'off'}"

    def stick(self, rad_s: float, page: str = "", seq: int = 0) -> str:
        """`seq` numbers a page's stick requests: HTTP requests can overtake each other (and
        run in parallel here), so an older one arriving late is dropped, not written."""
        sig = self.client.a2l[STICK]
        if not (math.isfinite(rad_s) and sig.lo <= rad_s <= sig.hi):
            raise UserError(f"stick {rad_s / DEG:g} °/s outside ±{sig.hi / DEG:.4g} °/s")
        with self._lock:
            if page:
                if seq <= self._stick_seq.get(page, -1):
                    return "stick: an older request, dropped"
                self._stick_seq[page] = seq
            self._stick_at = time.monotonic()
            if rad_s == self.stick_sent and rad_s != 0.0:
                return "stick held"  # a refresh from the page: the dead-man timer only
            write(self.client, STICK, rad_s)
            self.stick_sent = rad_s
        return f"stick {rad_s / DEG:+.2f} °/s"

    def set_param(self, name: str, value: float) -> str:
        sig = self.client.a2l.signals.get(name)
        if sig is None or sig.kind != "CHARACTERISTIC" or name.startswith("cmd_"):
            raise UserError(f"'{name}' is not a parameter")
        if not (math.isfinite(value) and sig.lo <= value <= sig.hi):
            raise UserError(f"{name} = {value!r} outside [{sig.lo!r}, {sig.hi!r}]")
        write(self.client, name, value)
        return f"{name} = {value!r} {sig.unit}".rstrip()

    # -- calibration table -------------------------------------------------------------------------

    def params(self) -> list[dict[str, Any]]:
        """Every A2L characteristic: unit, bounds, the value written (pending until the next
        step boundary commits it) and the value in effect (`<name>_active`)."""
        out = []
        for sig in self.client.a2l.signals.values():
            if sig.kind != "CHARACTERISTIC":
                continue
            value = read(self.client, sig.name)
            active_name = f"{sig.name}_active"
            active = (read(self.client, active_name) if active_name in self.client.a2l.signals
                      else value)
            out.append({"name": sig.name, "unit": sig.unit, "lo": sig.lo, "hi": sig.hi,
                        "value": value, "active": active, "command": sig.name.startswith("cmd_")})
        return out
