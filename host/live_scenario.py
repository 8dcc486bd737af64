"""A paper scenario flown against the live target: the one logic behind `sewt scenario run`
(host/commands/scenario.py) and the station's scenario job (host/station/jobs.py).

The tunnel is set up (gust off, its frequency, amplitude 0, the sensor bias of scenario 4),
the target armed with the scenario's switches, the stick and the gust played while every
measurement is recorded at 1 kHz, and then — whatever happened — the gust off, the bias off
and the target disarmed. `verdict` gives the figures of merit as `sewt sil N --json`.
"""

from __future__ import annotations

import dataclasses
import math
import socket
from collections.abc import Callable
from typing import Any

import numpy as np

from sewt.errors import UserError
from sewt.host.link import DEG, bump, fault_names, read, state_name, wait_state, write
from sewt.host.xcp_client import XcpClient

D = 1.0 / DEG
RAMP_S = 1.0  # as host/sil/scenarios.harmonic_gust: no roll drift from a gust switched on
GUSTED = (3, 4)  # the scenarios that need the tunnel's gust


def vwt_command(addr: str, text: str) -> str:
    host, _, port = addr.rpartition(":")
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.settimeout(2.0)
        try:
            sock.sendto(text.encode(), (host or "127.0.0.1", int(port)))
            reply = sock.recv(4096).decode()
        except (OSError, ValueError) as exc:
            raise UserError(f"virtual wind tunnel at {addr} does not answer ({exc})") from None
    if reply.startswith("error"):
        raise UserError(f"vwt: {reply}")
    return reply


def _set_up_tunnel(vwt: str, sc: Any) -> None:
    vwt_command(vwt, "gust off")
    if sc.number in GUSTED:
        vwt_command(vwt, f"gust hz {sc.gust_frequency_hz:g}")
        vwt_command(vwt, "gust amp 0")
    if any(sc.sensor_bias):  # scenario 4: the sensors off zero, as `sewt sil 4`
        vwt_command(vwt, "bias " + ",".join(float(b).hex() for b in sc.sensor_bias))


def _prepare(xcp: XcpClient, number: int) -> None:
    """Stick at zero, switches as the scenario starts, then arm."""
    state = state_name(read(xcp, "tm.state"))
    if state == "FAULT":
        raise UserError(f"target in FAULT ({fault_names(int(read(xcp, 'tm.faults')))}): "
                        "'sewt ack' first")
    on = 0.0 if number in GUSTED else 1.0
    write(xcp, "cmd_stick_roll_rate_rad_s", 0.0)
    write(xcp, "cmd_ctrl_enable", on)
    write(xcp, "cmd_gla_enable", on)
    if state == "DISARMED":
        bump(xcp, "cmd_arm_count")
    want = {"ARMED"} if number in GUSTED else {"ACTIVE"}
    got = wait_state(xcp, want, 1.0)
    if got not in want:
        raise UserError(f"target did not arm ({got}); see 'sewt status'")


def _finish(xcp: XcpClient) -> None:
    write(xcp, "cmd_stick_roll_rate_rad_s", 0.0)
    write(xcp, "cmd_ctrl_enable", 0.0)
    write(xcp, "cmd_gla_enable", 0.0)
    bump(xcp, "cmd_disarm_count")


def _wind_down(xcp: XcpClient, vwt: str, amplitude: float, biased: bool) -> None:
    """Gust off, the vwt's amplitude back and its sensor bias off, and the target disarmed
    even when the vwt does not answer (the disarm is not skipped by a vwt error)."""
    try:
        vwt_command(vwt, "gust off")
        vwt_command(vwt, f"gust amp {amplitude:g}")
        if biased:
            vwt_command(vwt, "bias 0,0,0,0,0")
    finally:
        _finish(xcp)


def _ticker(xcp: XcpClient, sc: Any, vwt: str, amplitude: float) -> Callable[[float], None]:
    sent: dict[str, float] = {}
    gust = amplitude / 2 if sc.number == 4 else amplitude  # half the gust in 4, as `sewt sil 4`
    hi = xcp.a2l["cmd_stick_roll_rate_rad_s"].hi  # the full-stick profile is at the bound

    def put(name: str, value: float) -> None:
        if sent.get(name) != value:
            write(xcp, name, value)
            sent[name] = value

    def run_up_gust(t: float) -> None:  # raised-cosine run-up through the vwt
        if sent.get("gust_amp") != gust:
            env = 0.5 - 0.5 * math.cos(math.pi * min(t / RAMP_S, 1.0))
            vwt_command(vwt, f"gust amp {env * gust:.6g}")
            sent["gust_amp"] = env * gust if t < RAMP_S else gust

    def tick(t: float) -> None:
        if sc.number in GUSTED:
            run_up_gust(t)
            on = 1.0 if t >= (sc.t_engage_s if sc.number == 4 else sc.t_switch_s) else 0.0
            put("cmd_ctrl_enable", on)
            put("cmd_gla_enable", on)
        if sc.number != 3:
            put("cmd_stick_roll_rate_rad_s", min(max(sc.stick(t), -hi), hi))

    return tick


@dataclasses.dataclass
class Flight:
    """What a flight recorded: the whole recording (`complete`) or what was taken before an
    error stopped it; kept here so an error while winding down loses nothing."""

    rec: Any = None
    complete: bool = False

    def interrupted(self, rec: Any) -> None:
        self.rec = rec


def fly(xcp: XcpClient, sc: Any, vwt: str, amplitude: float,
        on_tick: Callable[[float], None], flight: Flight) -> None:
    """The scenario from arming to disarming, recorded into `flight`. `on_tick(t)` runs
    before each command (progress, a stop request raising). The tunnel and the target are
    made safe on every way out."""
    from sewt.host.recording import measurements, record

    try:
        _set_up_tunnel(vwt, sc)
        _prepare(xcp, sc.number)
        if sc.number in GUSTED:
            vwt_command(vwt, "gust on")
        ticker = _ticker(xcp, sc, vwt, amplitude)

        def tick(t: float) -> None:
            on_tick(t)
            ticker(t)

        flight.rec = record(xcp, measurements(xcp), sc.duration_s, on_tick=tick,
                            on_interrupt=flight.interrupted)
        flight.complete = True
    finally:  # first the tunnel and the target safe, then whatever the caller does
        _wind_down(xcp, vwt, amplitude, any(sc.sensor_bias))


def gla_metrics(t: np.ndarray, d: dict[str, np.ndarray], t_switch: float,
                duration: float, gust_hz: float | None = None) -> dict[str, Any]:
    """The SIL's GLA figures (host/sil/metrics.gla) from a recording; the switch time is the
    recorded one (the first step the model saw the controller on)."""
    from sewt.host.sil import metrics

    flaps = np.column_stack([d[f"flap{i}_cmd_rad"] for i in range(1, 5)]) * D
    m = metrics.gla(t, d["mx_wt_nm"], flaps, (2.0, t_switch), (t_switch + 4.0, duration),
                    gust_hz)
    return {**m, "t_switch_s": t_switch}


def metrics_of(rec: Any, sc: Any) -> dict[str, Any]:
    from sewt.codegen.config import Config
    from sewt.host.commands.record import trace_of
    from sewt.host.sil import metrics

    t = rec.t_s
    if sc.number in GUSTED:
        ctrl = rec.data["ctrl_enable"]
        k = int(np.argmax(ctrl >= 1.0)) if (ctrl >= 1.0).any() else t.size - 1
        if sc.number == 4:  # the engagement the model saw, at its recorded step
            live = dataclasses.replace(sc, t_engage_s=float(t[k]))
            return metrics.compute(trace_of(rec), live, Config())
        return gla_metrics(t, rec.data, float(t[k]), float(t[-1]), sc.gust_frequency_hz)
    return metrics.compute(trace_of(rec), sc, Config())


def verdict(rec: Any, sc: Any) -> dict[str, Any]:
    """The figures of merit and what the run itself says: accepted only when the scenario's
    acceptance holds, the target never faulted and no sample was lost."""
    from sewt.codegen.config import Config
    from sewt.host.sil import metrics

    m = metrics_of(rec, sc)
    states = {state_name(s) for s in np.unique(rec.data["tm.state"])}
    faults = fault_names(int(np.bitwise_or.reduce(rec.data["tm.faults"].astype(np.int64))))
    gaps, lost = rec.gaps()
    ok = metrics.accepted(sc.number, m, Config()) and "FAULT" not in states and lost == 0
    return {"accepted": bool(ok), "metrics": m, "states": sorted(states), "faults": faults,
            "gaps": gaps, "samples_lost": lost}
