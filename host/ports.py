"""Local UDP ports for the processes a host starts (targets, virtual tunnels, tests).

A port found free by binding to 0 and closing is free only until the next bind(0) anywhere
on the machine, and the kernel picks those from the ephemeral range: a port handed to a
target can be taken before the target binds it, or handed out twice. So ports are drawn
below the ephemeral range, where no bind(0) ever lands, and never twice in one process.
"""

from __future__ import annotations

import random
import socket
from pathlib import Path

_EPHEMERAL_RANGE = Path("/proc/sys/net/ipv4/ip_local_port_range")
_LOWEST_PORT = 10000
_handed_out: set[int] = set()
_rng = random.Random()


def _ephemeral_low() -> int:
    try:
        return int(_EPHEMERAL_RANGE.read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return 32768  # Linux's default


def _bindable(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def _ephemeral_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def free_udp_port() -> int:
    """A UDP port on 127.0.0.1 that is free now and was not returned before."""
    high = _ephemeral_low()
    if high - _LOWEST_PORT >= 1000:
        for _ in range(200):
            port = _rng.randrange(_LOWEST_PORT, high)
            if port not in _handed_out and _bindable(port):
                _handed_out.add(port)
                return port
    while True:  # a machine whose ephemeral range starts low: the old way, but never twice
        port = _ephemeral_port()
        if port not in _handed_out:
            _handed_out.add(port)
            return port
