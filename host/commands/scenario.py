"""sewt scenario run 1|2|3|4 [--json] [--out FILE.mf4] [--vwt HOST:PORT] [--build-dir DIR]

The paper's scenarios against the live target: the stick profile (1, 2) or the harmonic
gust through the virtual wind tunnel's control port (3: controller and GLA off, then on at
6 s), every signal recorded at 1 kHz meanwhile, the figures of merit as `sewt sil N --json`
computes them. 4: bumpless engagement, live: 20 s armed with the controller off, the stick
fully deflected, half the gust running and the sensors biased as in `sewt sil 4` (the
tunnel's `bias` command, like the gust through its control port), then controller and GLA
on together; `engage_flap_jump_deg` and `engage_flap_peak_deg` as `sewt sil 4`.
"""

from __future__ import annotations

import argparse
import json
import math
import socket
import sys
from pathlib import Path
from typing import Any

import numpy as np

from sewt import outputs
from sewt.errors import UserError
from sewt.host.commands._common import Progress, add_build_dir
from sewt.host.link import (
    DEG,
    Session,
    bump,
    connect,
    fault_names,
    read,
    state_name,
    wait_state,
    write,
)
from sewt.host.xcp_client import XcpClient

D = 1.0 / DEG


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "scenario", help="run a paper scenario against the live target",
        usage="sewt scenario run {1,2,3,4} [--json] [--out FILE.mf4] [--vwt HOST:PORT] "
        "[--build-dir DIR] [--key FILE]",
        description="Arms the loaded target, plays scenario 1 (full stick, Fig. 11), 2 "
        "(alternating stick, Fig. 12) or 3 (8.5 Hz gust from the vwt, controller and GLA "
        "switched on at 6 s, Figs. 13-14) or 4 (engagement after 20 s with the controller off, "
        "stick deflected, gust on) while recording every signal, disarms, and prints "
        "the figures of merit. Exit 0 when the scenario's acceptance holds, 1 otherwise.",
    )
    p.add_argument("action", choices=["run"], metavar="run", help="run the scenario")
    p.add_argument("number", type=int, choices=[1, 2, 3, 4], metavar="{1,2,3,4}",
                   help="1 full stick (Fig. 11), 2 alternating stick (Fig. 12), 3 gust (Figs. "
                   "13-14, needs the vwt), 4 engagement after 20 s not engaged (needs the vwt)")
    add_build_dir(p)
    p.add_argument("--key", type=Path, metavar="FILE", help="seed & key secret (default: "
                   "the session's)")
    p.add_argument("--vwt", default="127.0.0.1:20011", metavar="HOST:PORT",
                   help="the virtual wind tunnel's control port (default 127.0.0.1:20011)")
    p.add_argument("--out", type=outputs.file, metavar="FILE.mf4",
                   help="recording (default DIR/scenarioN.mf4)")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.set_defaults(func=run)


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


def _prepare(xcp: XcpClient, number: int) -> None:
    """Stick at zero, switches as the scenario starts, then arm."""
    state = state_name(read(xcp, "tm.state"))
    if state == "FAULT":
        raise UserError(f"target in FAULT ({fault_names(int(read(xcp, 'tm.faults')))}): "
                        "'sewt ack' first")
    on = 0.0 if number in (3, 4) else 1.0
    write(xcp, "cmd_stick_roll_rate_rad_s", 0.0)
    write(xcp, "cmd_ctrl_enable", on)
    write(xcp, "cmd_gla_enable", on)
    if state == "DISARMED":
        bump(xcp, "cmd_arm_count")
    want = {"ARMED"} if number in (3, 4) else {"ACTIVE"}
    got = wait_state(xcp, want, 1.0)
    if got not in want:
        raise UserError(f"target did not arm ({got}); see 'sewt status'")


def _finish(xcp: XcpClient) -> None:
    write(xcp, "cmd_stick_roll_rate_rad_s", 0.0)
    write(xcp, "cmd_ctrl_enable", 0.0)
    write(xcp, "cmd_gla_enable", 0.0)
    bump(xcp, "cmd_disarm_count")


def _wind_down(xcp: XcpClient, vwt: str, amplitude: float, biased: bool = False) -> None:
    """Gust off, the vwt's amplitude back and its sensor bias off, and the target disarmed
    even when the vwt does not answer (the disarm is not skipped by a vwt error)."""
    try:
        vwt_command(vwt, "gust off")
        vwt_command(vwt, f"gust amp {amplitude:g}")
        if biased:
            vwt_command(vwt, "bias 0,0,0,0,0")
    finally:
        _finish(xcp)


def _keep(rec: Any, out: Path, meta: dict[str, str], complete: bool, stream: Any) -> None:
    """After an error: what was recorded goes to `out` (temporary file + rename, as always),
    and the line says where, before the error's own line. If even that fails, the line says
    where the samples are instead (write_mf4 keeps its temporary file and names it)."""
    from sewt.host.recording import gap_report, write_mf4

    if rec is None or not rec.samples:
        return
    rec.meta = dict(meta) if complete else {**meta, "stopped_early": "1"}
    early = "" if complete else " (stopped early)"
    try:
        write_mf4(rec, out)
    except UserError as exc:
        print(f"sewt scenario: {exc}", file=sys.stderr, flush=True)
        return
    print(f"wrote {out}: {gap_report(rec)}{early}", file=stream, flush=True)


RAMP_S = 1.0  # as host/sil/scenarios.harmonic_gust: no roll drift from a gust switched on


def _ticker(xcp: XcpClient, sc: Any, vwt: str, amplitude: float) -> Any:
    sent: dict[str, float] = {}

    def put(name: str, value: float) -> None:
        if sent.get(name) != value:
            write(xcp, name, value)
            sent[name] = value

    def tick(t: float) -> None:
        if sc.number == 4:
            if sent.get("gust_amp") != amplitude / 2:  # half the gust, as `sewt sil 4`
                env = 0.5 - 0.5 * math.cos(math.pi * min(t / RAMP_S, 1.0))
                vwt_command(vwt, f"gust amp {env * amplitude / 2:.6g}")
                sent["gust_amp"] = env * amplitude / 2 if t < RAMP_S else amplitude / 2
            hi = xcp.a2l["cmd_stick_roll_rate_rad_s"].hi
            put("cmd_stick_roll_rate_rad_s", min(max(sc.stick(t), -hi), hi))
            on = 1.0 if t >= sc.t_engage_s else 0.0
            put("cmd_ctrl_enable", on)
            put("cmd_gla_enable", on)
        elif sc.number == 3:
            if sent.get("gust_amp") != amplitude:  # raised-cosine run-up through the vwt
                env = 0.5 - 0.5 * math.cos(math.pi * min(t / RAMP_S, 1.0))
                vwt_command(vwt, f"gust amp {env * amplitude:.6g}")
                sent["gust_amp"] = env * amplitude if t < RAMP_S else amplitude
            on = 1.0 if t >= sc.t_switch_s else 0.0
            put("cmd_ctrl_enable", on)
            put("cmd_gla_enable", on)
        else:
            hi = xcp.a2l["cmd_stick_roll_rate_rad_s"].hi  # the full-stick profile is at the bound
            put("cmd_stick_roll_rate_rad_s", min(max(sc.stick(t), -hi), hi))

    return tick


def gla_metrics(t: np.ndarray, d: dict[str, np.ndarray], t_switch: float,
                duration: float) -> dict[str, Any]:
    """The SIL's GLA figures (host/sil/metrics.gla) from a recording; the switch time is the
    recorded one (the first step the model saw the controller on)."""
    from sewt.host.sil import metrics

    flaps = np.column_stack([d[f"flap{i}_cmd_rad"] for i in range(1, 5)]) * D
    m = metrics.gla(t, d["mx_wt_nm"], flaps, (2.0, t_switch), (t_switch + 4.0, duration))
    return {**m, "t_switch_s": t_switch}


def metrics_of(rec: Any, sc: Any) -> dict[str, Any]:
    from sewt.codegen.config import Config
    from sewt.host.commands.record import trace_of
    from sewt.host.sil import metrics

    t = rec.t_s
    if sc.number in (3, 4):
        ctrl = rec.data["ctrl_enable"]
        k = int(np.argmax(ctrl >= 1.0)) if (ctrl >= 1.0).any() else t.size - 1
        if sc.number == 4:  # the engagement the model saw, at its recorded step
            import dataclasses

            live = dataclasses.replace(sc, t_engage_s=float(t[k]))
            return metrics.compute(trace_of(rec), live, Config())
        return gla_metrics(t, rec.data, float(t[k]), float(t[-1]))
    return metrics.compute(trace_of(rec), sc, Config())


def run(args: argparse.Namespace) -> int:
    from sewt.codegen.config import Config
    from sewt.host.recording import gap_report, measurements, record, run_metadata, write_mf4
    from sewt.host.sil import metrics, scenarios
    from sewt.host.wing import load_wing

    session = Session.load(args.build_dir)
    amplitude = load_wing(None).gust_amplitude_m_s
    sc = scenarios.get(args.number, amplitude)
    out = args.out or outputs.check_file(args.build_dir / f"scenario{args.number}.mf4", "recording")
    vwt_command(args.vwt, "gust off")
    if args.number in (3, 4):
        vwt_command(args.vwt, f"gust hz {sc.gust_frequency_hz:g}")
        vwt_command(args.vwt, "gust amp 0")
    meta = run_metadata(args.build_dir, scenario=str(args.number), title=sc.title,
                        t_switch_s=f"{sc.t_switch_s:g}", gust_hz=f"{sc.gust_frequency_hz:g}")
    if any(sc.sensor_bias):  # scenario 4: the sensors off zero, as `sewt sil 4`
        vwt_command(args.vwt, "bias " + ",".join(float(b).hex() for b in sc.sensor_bias))
    rec = None
    partial: list[Any] = []  # what `record` took before an error stopped it
    try:
        with connect(session, unlock=True, key_file=args.key) as xcp:
            _prepare(xcp, args.number)
            try:
                if args.number in (3, 4):
                    vwt_command(args.vwt, "gust on")
                ticker = _ticker(xcp, sc, args.vwt, amplitude)
                with Progress(f"sewt scenario run {args.number}", sc.duration_s) as bar:
                    def tick(t: float) -> None:
                        ticker(t)
                        bar.update(t)

                    rec = record(xcp, measurements(xcp), sc.duration_s, on_tick=tick,
                                 on_interrupt=partial.append)
            finally:  # first the tunnel and the target safe, then the file
                _wind_down(xcp, args.vwt, amplitude, any(sc.sensor_bias))
    except BaseException:
        # the samples taken are not lost: on disk before the error reaches the user
        _keep(rec if rec is not None else (partial or [None])[0], out, meta, rec is not None,
              sys.stderr if args.json else sys.stdout)
        raise
    assert rec is not None  # record returned
    rec.meta = meta
    write_mf4(rec, out)
    m = metrics_of(rec, sc)
    states = {state_name(s) for s in np.unique(rec.data["tm.state"])}
    faults = fault_names(int(np.bitwise_or.reduce(rec.data["tm.faults"].astype(np.int64))))
    gaps, lost = rec.gaps()
    ok = metrics.accepted(args.number, m, Config()) and "FAULT" not in states and lost == 0
    doc = {"scenario": args.number, "title": sc.title, "accepted": ok, "live": True, **m,
           "samples": rec.samples, "samples_lost": lost, "gaps": gaps,
           "states": sorted(states), "faults": faults, "recording": str(out)}
    if args.json:
        print(json.dumps(doc))
    else:
        for k, v in doc.items():
            print(f"{k:>24}: {v}")
    print(f"wrote {out}: {gap_report(rec)}", file=sys.stderr if args.json else sys.stdout)
    if "FAULT" in states:
        print(f"warning: the target faulted during the run ({faults})", file=sys.stderr)
    return 0 if ok else 1
