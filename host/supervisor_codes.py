"""The supervisor's states and fault causes as the host names them, read from their one
definition, the C header the target is compiled from (target_c/supervisor.h): the enum
`sup_state_t` in order, and the `SUP_FAULT_<NAME> = 1u << <bit>` causes by bit. Nothing is
kept by hand on this side, so a new state or cause cannot drift from the target's."""

from __future__ import annotations

import re
from pathlib import Path

from sewt.paths import TARGET_C

HEADER = TARGET_C / "supervisor.h"


def parse(text: str) -> tuple[list[str], list[str]]:
    """(states in enum order, fault names indexed by bit) from the header's text."""
    enum = re.search(r"typedef enum \{(.*?)\} sup_state_t;", text, re.S)
    if enum is None:
        raise ValueError(f"{HEADER}: no sup_state_t enum")
    body = re.sub(r"/\*.*?\*/", "", enum.group(1), flags=re.S)
    states = [re.sub(r"\s*=.*", "", v).strip().removeprefix("SUP_")
              for v in body.split(",") if v.strip()]
    bits = {int(b): n for n, b in re.findall(r"SUP_FAULT_([A-Z_]+) = 1u << (\d+)", text)}
    if sorted(bits) != list(range(len(bits))):
        raise ValueError(f"{HEADER}: fault bits are not 0..{len(bits) - 1}: {sorted(bits)}")
    return states, [bits[i] for i in range(len(bits))]


def load(header: Path = HEADER) -> tuple[list[str], list[str]]:
    return parse(header.read_text(encoding="utf-8"))


STATES, FAULTS = load()
