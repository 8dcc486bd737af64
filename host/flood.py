"""Hostile traffic for the target's flood tests and benchmarks, as a process of its own
(`python -m sewt.host.flood KIND HOST PORT SECONDS`), so the flooder's own scheduling never
shares a GIL with the DAQ feeder:

- `can`: 65,000-byte datagrams to the DAQ port, as fast as the socket takes them;
- `xcp`: datagrams packed with XCP GET_SEED commands to the XCP port;
- `xcp-tcp`: the same packed GET_SEED/UNLOCK stream over TCP, on more connections than the
  target keeps (it evicts), none of which reads its answers (stalled readers); prints the
  messages sent;
- `xcp-auth SRC_PORT`: datagrams packed with badly tagged HEARTBEATs in the name of the
  keyed master on 127.0.0.1:SRC_PORT (a raw socket: root), each tag an HMAC for the target
  to check.

`tet_quantile_us` turns two snapshots of the target's TET histogram (`tet_hist=` in its
status line, 10 µs bins, the last one open) into a quantile of the steps in between.
"""

from __future__ import annotations

import contextlib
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
    if kind == "xcp-tcp":
        get_seed = struct.pack("<HH", 3, 0) + b"\xf8\x00\x01"  # GET_SEED CAL/PAG
        unlock = struct.pack("<HH", 34, 0) + b"\xf7\x20" + bytes(32)  # a wrong key
        return (get_seed + unlock) * (1400 // (len(get_seed) + len(unlock)))
    if kind == "xcp-auth":
        beat = b"\xf1\x02\x00\x00" + struct.pack("<I", 10**6) + bytes(16)  # a bad tag
        framed = struct.pack("<HH", len(beat), 0) + beat
        return framed * (1400 // len(framed))
    raise ValueError(f"unknown flood {kind!r} (can, xcp, xcp-tcp, xcp-auth)")


TCP_CONNECTIONS = 6  # more than the target's XCP_TCP_MAX_CONNS (4)


def flood_tcp(host: str, port: int, seconds: float) -> int:
    """Packed GET_SEED/UNLOCK on TCP_CONNECTIONS connections that never read, reconnecting
    when the target closes one; returns the messages sent (whole messages only)."""
    import selectors

    data = payload("xcp-tcp")
    per_payload = 1400 // 42 * 2
    sel = selectors.DefaultSelector()
    sent_bytes = 0
    end = time.monotonic() + seconds

    def open_one() -> None:
        with contextlib.suppress(OSError):
            s = socket.create_connection((host, port), timeout=1.0)
            s.setblocking(False)
            sel.register(s, selectors.EVENT_WRITE)

    for _ in range(TCP_CONNECTIONS):
        open_one()
    while time.monotonic() < end:
        for key, _ in sel.select(timeout=0.01):
            s = key.fileobj
            assert isinstance(s, socket.socket)
            try:
                sent_bytes += s.send(data)
            except BlockingIOError:
                pass
            except OSError:  # closed by the target (evicted): come back
                sel.unregister(s)
                s.close()
                open_one()
        if len(sel.get_map()) < TCP_CONNECTIONS:
            open_one()
    for key in list(sel.get_map().values()):
        key.fileobj.close()  # type: ignore[union-attr]
    return sent_bytes * per_payload // len(data)


def spoofed(src_port: int, dst_port: int, payload_: bytes) -> bytes:
    """An IPv4/UDP datagram 127.0.0.1:src_port → 127.0.0.1:dst_port for a raw socket."""
    udp = struct.pack("!HHHH", src_port, dst_port, 8 + len(payload_), 0) + payload_
    lo = socket.inet_aton("127.0.0.1")
    return struct.pack("!BBHHHBBH4s4s", 0x45, 0, 20 + len(udp), 0, 0, 64, socket.IPPROTO_UDP,
                       0, lo, lo) + udp


def send_spoofed(src_port: int, dst_port: int, payload_: bytes) -> None:
    """One datagram in the name of 127.0.0.1:src_port (a raw socket: root): a forger on the
    address and port of another socket of this host."""
    with socket.socket(socket.AF_INET, socket.SOCK_RAW, socket.IPPROTO_RAW) as raw:
        raw.sendto(spoofed(src_port, dst_port, payload_), ("127.0.0.1", 0))


def flood_spoofed(port: int, src_port: int, seconds: float) -> int:
    data = spoofed(src_port, port, payload("xcp-auth"))
    sent = 0
    with socket.socket(socket.AF_INET, socket.SOCK_RAW, socket.IPPROTO_RAW) as raw:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            for _ in range(64):
                try:
                    raw.sendto(data, ("127.0.0.1", 0))
                    sent += 1
                except OSError:
                    pass
    return sent


def flood(kind: str, host: str, port: int, seconds: float, src_port: int = 0) -> int:
    """Send until `seconds` have passed; returns the datagrams sent."""
    if kind == "xcp-tcp":
        return flood_tcp(host, port, seconds)
    if kind == "xcp-auth":
        return flood_spoofed(port, src_port, seconds)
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


def tet_quantile_us(before: str, after: str, q: float) -> int:
    """The q-quantile TET (upper bin edge, µs) of the steps between two `tet_hist`
    snapshots; the open last bin reports as its lower edge + 1 bin (i.e. '≥ that')."""
    a = [int(v) for v in before.split(",")]
    b = [int(v) for v in after.split(",")]
    counts = [y - x for x, y in zip(a, b, strict=True)]
    total = sum(counts)
    seen = 0
    for i, c in enumerate(counts):
        seen += c
        if total and seen >= q * total:
            return (i + 1) * TET_BIN_US
    return len(counts) * TET_BIN_US


if __name__ == "__main__":
    kind_, host_, port_, seconds_ = sys.argv[1:5]
    src_ = int(sys.argv[5]) if len(sys.argv) > 5 else 0
    print(flood(kind_, host_, int(port_), float(seconds_), src_), flush=True)
