"""Hostile traffic for the target's flood tests and benchmarks, as a process of its own
(`python -m sewt.host.flood KIND HOST PORT SECONDS`), so the flooder's own scheduling never
shares a GIL with the DAQ feeder:

- `can`: 65,000-byte datagrams to the DAQ port, as fast as the socket takes them;
- `xcp`: datagrams packed with XCP GET_SEED commands to the XCP port.

`p99_us` turns two snapshots of the target's TET histogram (`tet_hist=` in its status line,
10 µs bins, the last one open) into the 99th percentile of the steps in between.
"""

from __future__ import annotations

import socket
import struct
import sys
import time

TET_BIN_US = 10


def payload(kind: str) -> bytes:
    if kind == "can":
        return b"\x02\x00\x00\xff\xff" + bytes(65000 - 5)  # a cannelloni header, then junk
    if kind == "xcp":
        get_seed = struct.pack("<HH", 2, 0) + b"\xf8\x00"  # LEN, CTR, GET_SEED mode 0
        return get_seed * (1400 // len(get_seed))
    raise ValueError(f"unknown flood {kind!r} (can, xcp)")


def flood(kind: str, host: str, port: int, seconds: float) -> int:
    """Send until `seconds` have passed; returns the datagrams sent."""
    data = payload(kind)
    sent = 0
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 1 << 22)
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            for _ in range(64):
                try:
                    s.sendto(data, (host, port))
                    sent += 1
                except OSError:
                    pass  # a full buffer or a refused port: keep going
    return sent


def p99_us(before: str, after: str) -> int:
    """The 99th percentile TET (upper bin edge, µs) of the steps between two `tet_hist`
    snapshots; the open last bin reports as its lower edge + 1 bin (i.e. '≥ that')."""
    a = [int(v) for v in before.split(",")]
    b = [int(v) for v in after.split(",")]
    counts = [y - x for x, y in zip(a, b, strict=True)]
    total = sum(counts)
    seen = 0
    for i, c in enumerate(counts):
        seen += c
        if total and seen >= 0.99 * total:
            return (i + 1) * TET_BIN_US
    return len(counts) * TET_BIN_US


if __name__ == "__main__":
    kind_, host_, port_, seconds_ = sys.argv[1:5]
    print(flood(kind_, host_, int(port_), float(seconds_)), flush=True)
