"""Units and descriptions of the runtime's measurements (tm.*, xcp.*, host_cmd.*) for the A2L.

The model's signals carry unit and doc in the manifest; the runtime's structs
(target_c/host_link.h `target_telemetry_t`, target_c/xcp/xcp_slave.h `xcp_stats_t`) do
not, so they are stated here, once, by A2L name. `host_cmd.*` is described by
codegen/host_commands.py (the same text as the `cmd_*` CHARACTERISTICs).

A member missing here still gets a unit from its name (`_ns` → ns, a counter → count)
and a generic description; tests/test_a2l.py checks that every member of the built
target is listed, so a new member is caught by the suite, not by a failing build.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

COUNT = "count"  # an event counter: dimensionless by declaration
ONE = "1"  # a flag, an enumeration or a bit set: dimensionless by declaration

_TM: dict[str, tuple[str, str]] = {
    "step_counter": (COUNT, "steps completed, this one included: a gap in DAQ is a lost sample"),
    "state": (ONE, "supervisor state (sup_state_t: 0 DISARMED, 1 ARMED, 2 ACTIVE, 3 FAULT)"),
    "faults": (ONE, "latched fault bits (supervisor_codes: DAQ timeout, NaN input, ...)"),
    "last_faults": (ONE, "fault bits raised in the last step"),
    "tet_ns": ("ns", "task execution time of the previous step"),
    "tet_max_ns": ("ns", "largest task execution time since start"),
    "tet_sum_ns": ("ns", "sum of task execution times: mean TET = d(sum)/d(step_counter)"),
    "overruns": (COUNT, "steps that ended after their deadline"),
    "skipped_periods": (COUNT, "periods skipped after late wake-ups"),
    "consecutive_overruns": (COUNT, "overruns in a row (fault at --overrun-limit)"),
    "daq_fresh": (ONE, "1: every DAQ message arrived within its timeout"),
    "daq_age_steps": ("step", "age of the oldest DAQ message, in 1 ms steps"),
    "host_link_lost": (COUNT, "host link losses while supervised (HOST_LINK fault)"),
    "arm_rejects": (COUNT, "arm requests refused by the supervisor"),
    "params_match": (ONE, "1: the live parameters hash to the expected params_sha256"),
    "commits": (COUNT, "calibration commits that took effect at a step boundary"),
    "resets": (COUNT, "model-state resets done (DISARMED only): a replay restarts there"),
    "flap1_rad": ("rad", "flap 1 angle after the target's limits (neutral unless ACTIVE)"),
    "flap2_rad": ("rad", "flap 2 angle after the target's limits (neutral unless ACTIVE)"),
    "flap3_rad": ("rad", "flap 3 angle after the target's limits (neutral unless ACTIVE)"),
    "flap4_rad": ("rad", "flap 4 angle after the target's limits (neutral unless ACTIVE)"),
}

_XCP: dict[str, tuple[str, str]] = {
    "rx_packets": (COUNT, "XCP packets received"),
    "rx_malformed": (COUNT, "datagrams or frames rejected by the framing (short, bad LEN)"),
    "rx_foreign": (COUNT, "datagrams from another peer while connected"),
    "rx_unconnected": (COUNT, "commands other than CONNECT while disconnected (ignored)"),
    "cmd_errors": (COUNT, "ERR packets sent, all causes"),
    "cmd_unknown": (COUNT, "commands answered ERR_CMD_UNKNOWN"),
    "cmd_syntax": (COUNT, "commands answered ERR_CMD_SYNTAX (too short or too long)"),
    "unlock_failures": (COUNT, "failed seed & key unlocks"),
    "writes_rejected": (COUNT, "DOWNLOADs refused (locked, out of range, not writable)"),
    "writes_accepted": (COUNT, "DOWNLOADs accepted into a calibration shadow"),
    "commits": (COUNT, "shadow to active copies at a step boundary"),
    "dto_sent": (COUNT, "DAQ packets sent"),
    "dto_dropped": (COUNT, "DAQ packets the transport could not send"),
    "link_losses": (COUNT, "supervised sessions whose heartbeat went stale"),
    "auth_accepted": (COUNT, "authenticated commands with a valid, fresh tag"),
    "auth_rejected": (COUNT, "authenticated commands refused (bad tag, stale counter, no key)"),
    "plain_writes_refused": (COUNT, "plain DOWNLOADs refused once authentication is in force"),
    "disconnects_refused": (COUNT, "unauthenticated DISCONNECTs of a keyed session refused"),
    "disarms": (COUNT, "DISARM requests, any source"),
    "disarm_source_ip": (ONE, "IPv4 address of the last DISARM, network byte order"),
    "disarm_source_port": (ONE, "UDP port of the last DISARM"),
    "preemptions": (COUNT, "sessions ended by a keyed master's PREEMPT"),
    "unlock_backoffs": (COUNT, "GET_SEED/PREEMPT refused during the unlock back-off"),
    "key_cmds_dropped": (COUNT, "second GET_SEED/UNLOCK/PREEMPT in one datagram, dropped"),
    "sessions_terminated": (COUNT, "EV_SESSION_TERMINATED events sent"),
    "rx_locked_cut": (COUNT, "datagrams cut after their first message before unlock"),
    "auth_cmds_dropped": (COUNT, "authenticated commands past the 2nd in one datagram, dropped"),
}

RUNTIME_DOCS: dict[str, tuple[str, str]] = {
    **{f"tm.{k}": v for k, v in _TM.items()},
    **{f"xcp.{k}": v for k, v in _XCP.items()},
}


def implicit_unit(name: str, unit: str = "") -> str:
    """A unit for a value declared without one: from the name's suffix, else dimensionless."""
    if unit:
        return unit
    for suffix, u in (("_ns", "ns"), ("_us", "us"), ("_ms", "ms"), ("_rad", "rad"),
                      ("_steps", "step")):
        if name.endswith(suffix):
            return u
    return COUNT if name.endswith(("_count", "_counter")) else ONE


def runtime_docs(manifest: Mapping[str, Any]) -> dict[str, tuple[str, str]]:
    """(unit, description) by A2L name: the tables above plus host_cmd.* from the commands."""
    from sewt.codegen.host_commands import host_commands_of

    docs = dict(RUNTIME_DOCS)
    for c in host_commands_of(manifest):
        docs[f"host_cmd.{c.member}"] = (implicit_unit(c.member, c.unit),
                                        f"{c.doc} (as committed)")
    return docs


def leaf_doc(docs: Mapping[str, tuple[str, str]], name: str, unit: str, doc: str
             ) -> tuple[str, str]:
    """The (unit, description) of one runtime leaf: the table's, else derived."""
    if name in docs:
        return docs[name]
    member = name.rsplit(".", 1)[-1]
    return implicit_unit(member, unit), f"{doc}: {member}" if doc else member
