"""The operator commands of `sewt-target` (host_cmd_t in target_c/host_link.h): one
definition of each command's XCP name, bounds, unit and meaning.

The target's DOWNLOAD bounds (the generated sewt_host_cmd_bounds.c that host_link.c
registers) and the A2L CHARACTERISTICs the host reads its limits from are both rendered
from `host_commands()`; nothing is kept equal by hand.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from sewt.codegen.config import DEG, Pilot

# Request counters stay exact in a double far beyond a campaign (2^53 ≫ 1e9).
COUNT_MAX = 1.0e9


@dataclass(frozen=True)
class HostCommand:
    """One double of host_cmd_t: the XCP writes outside [lo, hi] are refused."""

    member: str  # field of host_cmd_t
    lo: float
    hi: float
    unit: str
    doc: str
    switch: bool = False  # a boolean: the slave accepts exactly lo or hi

    @property
    def a2l_name(self) -> str:
        """"cmd_": the model has inputs of the same names (what the target passes on)."""
        return f"cmd_{self.member}"


def stick_limit_rad_s(pilot: Pilot) -> float:
    """The pilot model's stick rate limit: the stick command's bound. The supervisor's
    broken-link bound (SEWT_TARGET_STICK_MAX_RAD_S) is twice this."""
    return pilot.stick_rate_limit_deg_s * DEG


def host_commands(pilot: Pilot) -> list[HostCommand]:
    """In host_cmd_t's order."""
    stick = stick_limit_rad_s(pilot)
    return [
        HostCommand("arm_count", 0.0, COUNT_MAX, "", "arm requests: the host increments it"),
        HostCommand("disarm_count", 0.0, COUNT_MAX, "",
                    "disarm requests: the host increments it"),
        HostCommand("ack_count", 0.0, COUNT_MAX, "",
                    "fault acknowledgements: the host increments it"),
        HostCommand("ctrl_enable", 0.0, 1.0, "", "controller switch, 0 or 1", switch=True),
        HostCommand("gla_enable", 0.0, 1.0, "", "gust load alleviation switch, 0 or 1",
                    switch=True),
        HostCommand("stick_roll_rate_rad_s", -stick, stick, "rad/s",
                    "pilot stick: roll-rate command"),
        HostCommand("reset_count", 0.0, COUNT_MAX, "",
                    "model-state resets (DISARMED only): the host increments it"),
    ]


def host_commands_of(manifest: Mapping[str, Any]) -> list[HostCommand]:
    """The commands of the configuration a generated tree was made from."""
    return host_commands(Pilot.model_validate(manifest["config"]["pilot"]))
