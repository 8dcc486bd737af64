"""The operator's one-shot verbs on the loaded target (DIR/target.json), over XCP:

    sewt status | arm | disarm | ack | reset | ctrl on|off | gla on|off | stick DEG_PER_S
    sewt get NAME | set PARAM VALUE

The verbs go through the supervising agent (`sewt supervise`, started by `sewt load`) when
it runs; otherwise they connect directly (writes UNLOCK with DIR/xcp.key, or --key FILE,
which also bypasses the agent), but a direct verb does not supervise: the target will not
arm for it. Requests (arm, ack) increment the target's request counters; the supervisor
decides (docs/supervisor.md). `disarm` needs neither key nor session: the XCP DISARM
command is taken from any source, even while another master holds the link.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from sewt.errors import UserError
from sewt.host.commands._common import add_build_dir
from sewt.host.link import (
    DEG,
    Session,
    arm_refusal,
    bump,
    command_port,
    connect,
    fault_names,
    parse_status,
    read,
    read_many,
    state_name,
    wait_state,
    write,
)
from sewt.host.supervising import AgentClient
from sewt.host.xcp_client import A2l as XcpA2l
from sewt.host.xcp_client import XcpClient, send_disarm

NO_SUPERVISOR = ("no supervising session: start 'sewt supervise --build-dir DIR' "
                 "('sewt load' starts it unless --no-supervise)")

STATUS_SIGNALS = ["tm.step_counter", "tm.faults", "tm.last_faults", "tm.tet_ns", "tm.tet_max_ns",
                  "tm.overruns", "tm.skipped_periods", "tm.daq_fresh", "tm.daq_age_steps",
                  "tm.host_link_lost", "tm.arm_rejects", "tm.params_match", "phi_rad", "p_rad_s",
                  "ctrl_enable", "gla_enable", "stick_roll_rate_rad_s"]


def _common(p: argparse.ArgumentParser, key: bool = True) -> None:
    add_build_dir(p)
    if key:
        p.add_argument("--key", type=Path, metavar="FILE",
                       help="seed & key secret (default: the session's DIR/xcp.key)")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("status", help="supervisor state, faults, TET, DAQ freshness, link",
                       description="One line: supervisor state, faults, TET, DAQ freshness, "
                       "host link, switches, stick and roll angle of the loaded target (the XCP "
                       "link, or the target's text port while another master holds XCP).")
    _common(p, key=False)
    p.set_defaults(func=run_status)
    for verb, what in (("arm", "arm the target (every arming check must hold)"),
                       ("disarm", "disarm: flaps to neutral"),
                       ("ack", "acknowledge a fault (FAULT → DISARMED once the causes are gone)"),
                       ("reset", "model states to their initial values (only while DISARMED)")):
        p = sub.add_parser(verb, help=what)
        _common(p)
        p.set_defaults(func=run_request, request=verb)
    for verb, what in (("ctrl", "switch the controller on or off"),
                       ("gla", "switch gust load alleviation on or off")):
        p = sub.add_parser(verb, help=what)
        p.add_argument("switch", choices=["on", "off"], help="on or off")
        _common(p)
        p.set_defaults(func=run_switch)
    p = sub.add_parser("stick", help="pilot stick: roll-rate command in °/s",
                       description="Set the pilot stick, a roll-rate command in °/s: within "
                       "± the bound of cmd_stick_roll_rate_rad_s in the A2L (the pilot's stick "
                       "rate limit, ±15 °/s by default); 0 releases the stick.")
    p.add_argument("deg_per_s", type=float, metavar="DEG_PER_S",
                   help="roll-rate command in °/s, e.g. 15 (full right) or -7.5; 0 centres")
    _common(p)
    p.set_defaults(func=run_stick)
    p = sub.add_parser("get", help="read a parameter or measurement by its A2L name",
                       description="Read NAME from the loaded target; --list prints every A2L "
                       "name with its unit, bounds and whether 'sewt set' writes it (from the "
                       "loaded session's A2L, else DIR/sewt-target.a2l; no target needed).")
    p.add_argument("name", nargs="?", help="A2L name, e.g. phi_rad or k_rate_1_s")
    p.add_argument("--list", action="store_true", help="list the A2L names instead")
    _common(p, key=False)
    p.set_defaults(func=run_get)
    p = sub.add_parser("set", help="write a parameter (bounds checked, takes effect at a step "
                       "boundary)")
    p.add_argument("name", help="parameter name (see 'sewt get --list': writable ones)")
    p.add_argument("value", type=float, help="new value, in the unit 'sewt get --list' shows")
    _common(p)
    p.set_defaults(func=run_set)


def status_line(xcp: XcpClient) -> str:
    v = read_many(xcp, ["tm.state", *STATUS_SIGNALS])  # one request, few SHORT_UPLOADs
    return (f"state={state_name(v['tm.state'])} faults={fault_names(int(v['tm.faults']))} "
            f"last_faults={fault_names(int(v['tm.last_faults']))} step={int(v['tm.step_counter'])} "
            f"tet_us={v['tm.tet_ns'] / 1e3:.1f} tet_max_us={v['tm.tet_max_ns'] / 1e3:.1f} "
            f"overruns={int(v['tm.overruns'])} skipped={int(v['tm.skipped_periods'])} "
            f"daq_fresh={int(v['tm.daq_fresh'])} daq_age_steps={int(v['tm.daq_age_steps'])} "
            f"host_link_lost={int(v['tm.host_link_lost'])} arm_rejects={int(v['tm.arm_rejects'])} "
            f"params_match={int(v['tm.params_match'])} ctrl={int(v['ctrl_enable'])} "
            f"gla={int(v['gla_enable'])} stick_deg_s={v['stick_roll_rate_rad_s'] / DEG:.2f} "
            f"phi_deg={v['phi_rad'] / DEG:.2f} p_deg_s={v['p_rad_s'] / DEG:.2f} "
            f"locked={int(xcp.calibration_locked())}")


def run_status(args: argparse.Namespace) -> int:
    session = Session.load(args.build_dir)
    try:
        with connect(session) as xcp:
            print(status_line(xcp))
    except UserError:
        # another master (monitor, record) holds the XCP link: a local target still
        # answers `status` on its text port
        line = command_port(session, "status")
        if line is None:
            raise
        print(f"{line} (text port: XCP busy)")
    return 0


def _reject_reason(session: Session) -> str:
    line = command_port(session, "status")
    return arm_refusal(parse_status(line)) if line else "see sewt status"


def _state_anyhow(session: Session) -> str:
    """The supervisor state through the agent, a direct session or the text port; '?'."""
    try:
        with connect(session, timeout_s=1.0) as xcp:
            return state_name(read(xcp, "tm.state"))
    except UserError:
        line = command_port(session, "status")
        return parse_status(line).get("state", "?") if line else "?"


def run_disarm(session: Session) -> int:
    """DISARM from any source (no session, no key): works while anyone holds the link."""
    before = _state_anyhow(session)
    if not send_disarm(session.host, session.xcp_port, transport=session.xcp_transport):
        raise UserError(f"no XCP answer to DISARM from {session.host}:{session.xcp_port}")
    end = time.monotonic() + 1.0
    state = _state_anyhow(session)
    while state not in ("DISARMED", "FAULT") and time.monotonic() < end:
        time.sleep(0.02)
        state = _state_anyhow(session)
    print(f"disarm: {before} -> {state}")
    return 0


def run_request(args: argparse.Namespace) -> int:
    session = Session.load(args.build_dir)
    if args.request == "disarm":
        return run_disarm(session)
    with connect(session, unlock=True, key_file=args.key,
                 supervise=False) as xcp:
        before = state_name(read(xcp, "tm.state"))
        if args.request == "ack" and before != "FAULT":
            print(f"ack: {before} (no fault to acknowledge)")
            return 0
        if args.request == "reset" and before != "DISARMED":
            raise UserError(f"reset refused ({before}): only while DISARMED")
        rejects = read(xcp, "tm.arm_rejects")
        bump(xcp, f"cmd_{args.request}_count")
        want = {"arm": {"ARMED", "ACTIVE"}, "ack": {"DISARMED"},
                "reset": {"DISARMED"}}[args.request]
        state = wait_state(xcp, want, 0.5)
        if args.request == "arm" and state not in want:
            time.sleep(0.05)
            reason = _reject_reason(session) if read(xcp, "tm.arm_rejects") > rejects else state
            if not isinstance(xcp, AgentClient):
                reason += f" ({NO_SUPERVISOR})"
            raise UserError(f"arm refused ({before}): {reason}")
        if args.request == "ack" and state not in want:
            faults = fault_names(int(read(xcp, "tm.faults")))
            raise UserError(f"ack refused ({state}): fault cause still present ({faults})")
        print(f"{args.request}: {before} -> {state}")
    return 0


def run_switch(args: argparse.Namespace) -> int:
    session = Session.load(args.build_dir)
    name = {"ctrl": "cmd_ctrl_enable", "gla": "cmd_gla_enable"}[args.verb]
    with connect(session, unlock=True, key_file=args.key,
                 supervise=False) as xcp:
        write(xcp, name, 1.0 if args.switch == "on" else 0.0)
        state = wait_state(xcp, {"ACTIVE"} if args.verb == "ctrl" and args.switch == "on"
                           else {"ARMED", "ACTIVE", "DISARMED", "FAULT"}, 0.3)
        print(f"{args.verb} {args.switch} (state {state})")
    return 0


def run_stick(args: argparse.Namespace) -> int:
    session = Session.load(args.build_dir)
    with connect(session, unlock=True, key_file=args.key,
                 supervise=False) as xcp:
        sig = xcp.a2l["cmd_stick_roll_rate_rad_s"]
        rad = args.deg_per_s * DEG  # degrees at the edge, SI inside
        if not (math.isfinite(rad) and sig.lo <= rad <= sig.hi):
            raise UserError(f"stick {args.deg_per_s:g} °/s outside ±{sig.hi / DEG:.4g} °/s")
        write(xcp, "cmd_stick_roll_rate_rad_s", rad)
        print(f"stick {args.deg_per_s:g} °/s")
    return 0


def _a2l_of(root: Path) -> tuple[XcpA2l, Path]:
    try:
        session = Session.load(root)
        return session.a2l_model(), Path(session.a2l)
    except UserError:
        path = root / "sewt-target.a2l"
        if not path.is_file():
            raise UserError(f"{root}: no loaded target and no {path.name} "
                            f"(run 'sewt build --build-dir {root}')") from None
        return XcpA2l.load(path), path


def list_names(root: Path) -> int:
    """Every A2L name: kind, unit, bounds, writable by `sewt set` (cmd_* by the verbs)."""
    a2l, path = _a2l_of(root)
    def bound(x: float) -> str:
        return "-" if abs(x) >= 1e300 else f"{x:.6g}"  # a double's whole range: unbounded

    print(f"# {len(a2l.signals)} names in {path}")
    print(f"{'name':32s} {'kind':11s} {'unit':11s} {'min':>10s} {'max':>10s}  writable")
    for name, sig in sorted(a2l.signals.items()):
        if sig.kind == "CHARACTERISTIC":
            kind, how = "parameter", "by verb" if name.startswith("cmd_") else "sewt set"
        else:
            kind, how = "measurement", "no"
        print(f"{name:32s} {kind:11s} {sig.unit or '-':11s} {bound(sig.lo):>10s} "
              f"{bound(sig.hi):>10s}  {how}")
    return 0


def run_get(args: argparse.Namespace) -> int:
    if args.list:
        return list_names(args.build_dir)
    if args.name is None:
        raise UserError("give an A2L NAME to read, or --list for all names")
    session = Session.load(args.build_dir)
    with connect(session) as xcp:
        sig = xcp.a2l[args.name] if args.name in xcp.a2l.signals else None
        if sig is None:
            raise UserError(f"no parameter or measurement '{args.name}' in {session.a2l}")
        value = read(xcp, args.name)
        extra = ""
        if sig.kind == "CHARACTERISTIC" and f"{args.name}_active" in xcp.a2l.signals:
            active = read(xcp, f"{args.name}_active")
            extra = "" if active == value else f" (active {active!r}, pending commit)"
        print(f"{args.name} = {value!r} {sig.unit}".rstrip() + extra)
    return 0


def run_set(args: argparse.Namespace) -> int:
    session = Session.load(args.build_dir)
    a2l = session.a2l_model()
    sig = a2l.signals.get(args.name)
    if sig is None or sig.kind != "CHARACTERISTIC" or args.name.startswith("cmd_"):
        raise UserError(f"'{args.name}' is not a parameter of {session.a2l}")
    if not (math.isfinite(args.value) and sig.lo <= args.value <= sig.hi):
        raise UserError(f"{args.name} = {args.value!r} outside [{sig.lo!r}, {sig.hi!r}]"
                        f"{' ' + sig.unit if sig.unit else ''}")
    with connect(session, unlock=True, key_file=args.key,
                 supervise=False) as xcp:
        write(xcp, args.name, args.value)
        print(f"{args.name} = {args.value!r} {sig.unit}".rstrip())
    return 0
