"""Seed corpus for fuzz_xcp: real XCP sessions, written in the harness's command grammar.

fuzz_xcp.c decodes its input as a sequence of ops (see the comment at its top); the op
table comes from the binary itself (`FUZZ_XCP_OPS=1 fuzz_xcp`), so the encoding here cannot
drift from the decoder. Addresses inside the harness's measurement and calibration areas
are written as (area, offset), anything else as an absolute address; the harness is built
non-PIE, so `nm` gives the areas. The seed random source is fixed (0x5A bytes), so the
harness's key op is the valid key and the fuzzer starts from unlocked sessions.
usage: python fuzz/make_seeds.py FUZZ_XCP_BINARY OUT_DIR
"""

from __future__ import annotations

import os
import struct
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

CONNECT = bytes([0xFF, 0x00])
RES_CAL_PAG, RES_DAQ = 0x01, 0x04
STEP = "step"  # a datagram boundary and a step (commit, event, link check)


def issue9_packets(small: int, big: int) -> list[bytes]:
    """Issue 9's reproducer, as XCP packets (no transport header): select a list holding one
    4-byte entry at `small`, then fill its ODT with 19 entries of 248 bytes at `big` and start
    it with START_STOP_SYNCH. No unlock. Before the fix: 4,721 bytes copied into the 1,024-byte
    DTO buffer at the next event."""
    return [
        CONNECT,
        bytes([0xD6]),  # FREE_DAQ
        bytes([0xD5, 0]) + struct.pack("<H", 1),  # ALLOC_DAQ 1
        bytes([0xD4, 0]) + struct.pack("<HB", 0, 1),  # ALLOC_ODT list 0: 1
        bytes([0xD3, 0]) + struct.pack("<HBB", 0, 0, 20),  # ALLOC_ODT_ENTRY 20
        bytes([0xE0, 0x10]) + struct.pack("<HHBB", 0, 0, 1, 0),  # SET_DAQ_LIST_MODE event 0
        bytes([0xE2, 0]) + struct.pack("<HBB", 0, 0, 0),  # SET_DAQ_PTR 0/0/0
        bytes([0xE1, 0xFF, 4, 0]) + struct.pack("<I", small),  # WRITE_DAQ 4 bytes
        bytes([0xDE, 0x02]) + struct.pack("<H", 0),  # START_STOP_DAQ_LIST select
        bytes([0xE2, 0]) + struct.pack("<HBB", 0, 0, 1),  # SET_DAQ_PTR 0/0/1
        *[bytes([0xE1, 0xFF, 248, 0]) + struct.pack("<I", big)] * 19,  # 19 x WRITE_DAQ 248
        bytes([0xDD, 0x01]),  # START_STOP_SYNCH start selected
    ]


@dataclass(frozen=True)
class Op:
    index: int
    name: str
    kind: int
    code: int
    head: int
    has_addr: bool
    tail: int


TAIL_DATA, TAIL_KEY = 1, 2
AUTH_DOWNLOAD, HEARTBEAT, AUTH_UPLOAD = 0x01, 0x02, 0x07


@dataclass(frozen=True)
class Auth:
    """An authenticated USER_CMD, tagged by the harness with the slave's session key (the
    `auth` row: SUB N FLAGS address data); flags bit 0 replays the last counter, bit 1
    corrupts the tag."""

    sub: int
    n: int = 0
    addr: int = 0
    data: bytes = b""
    flags: int = 0


@dataclass
class Encoder:
    """XCP packets → the harness's grammar."""

    ops: dict[str, Op]
    areas: list[tuple[int, int]]  # (base, size) of areas 0, 1, 2

    def by_code(self, code: int) -> Op:
        return next(o for o in self.ops.values() if o.kind == 0 and o.code == code)

    def address(self, addr: int) -> bytes:
        for area, (base, size) in enumerate(self.areas):
            if base <= addr < base + size:
                return struct.pack("<BH", area, addr - base)
        return struct.pack("<BHI", 3, 0, addr)

    def packet(self, p: bytes) -> bytes:
        op = self.by_code(p[0])
        if op.tail == TAIL_KEY:
            return bytes([op.index, 0])  # the valid key, in one part
        out = bytes([op.index]) + p[1 : 1 + op.head]
        rest = p[1 + op.head :]
        if op.has_addr:
            out += self.address(struct.unpack("<I", rest[:4])[0])
            rest = rest[4:]
        if op.tail == TAIL_DATA:
            out += rest
        elif rest:
            raise ValueError(f"{op.name}: {len(rest)} bytes the grammar has no place for")
        return out

    def auth(self, a: Auth) -> bytes:
        return bytes([self.ops["auth"].index, a.sub, a.n, a.flags]) + self.address(a.addr) + a.data

    def item(self, i: bytes | str | Auth) -> bytes:
        if isinstance(i, str):
            return bytes([self.ops[i].index])
        return self.auth(i) if isinstance(i, Auth) else self.packet(i)

    def program(self, items: list[bytes | str | Auth]) -> bytes:
        return b"".join(self.item(i) for i in items)


def unlock(resource: int) -> list[bytes | str]:
    """GET_SEED and UNLOCK, each in a datagram of its own: until something is unlocked the
    slave handles only the first message of a datagram."""
    return [bytes([0xF8, 0x00, resource]), STEP, bytes([0xF7, 32]) + bytes(32), STEP]


def stepped(items: list[bytes | str | Auth]) -> list[bytes | str | Auth]:
    """Each command in its own datagram, as pyxcp sends them."""
    return [x for i in items for x in ([i] if isinstance(i, str) else [i, STEP])]


def every_command(measure: int, shadow: int) -> list[bytes | str]:
    """Each command once, unlocked: the corpus reaches every handler from the start."""
    return [
        CONNECT, STEP, *unlock(RES_CAL_PAG), *unlock(RES_DAQ), bytes([0xFD]), bytes([0xFC]),
        bytes([0xFB]), bytes([0xFA, 0]), bytes([0xFA, 5]), bytes([0xEA, 1, 0]),
        bytes([0xEB, 3, 0, 0]), bytes([0xF1, 0x05]),
        bytes([0xF6, 0, 0, 0]) + struct.pack("<I", measure), bytes([0xF5, 8]),
        bytes([0xF4, 8, 0, 0]) + struct.pack("<I", measure),
        bytes([0xF6, 0, 0, 0]) + struct.pack("<I", shadow),
        bytes([0xF0, 8]) + struct.pack("<d", 0.25),
        bytes([0xED, 8, 0, 0]) + struct.pack("<I", shadow + 8) + struct.pack("<d", -0.5),
        bytes([0xDA]), bytes([0xD9]), bytes([0xD7, 0, 0, 0]), bytes([0xDC]),
        *daq_setup(measure), bytes([0xDE, 0x01, 0, 0]), STEP, STEP, bytes([0xDD, 0x00]),
        bytes([0xFE]), STEP,
    ]  # fmt: skip


def daq_setup(measure: int) -> list[bytes | str]:
    return [
        bytes([0xD6]), bytes([0xD5, 0]) + struct.pack("<H", 1),
        bytes([0xD4, 0]) + struct.pack("<HB", 0, 1),
        bytes([0xD3, 0]) + struct.pack("<HBB", 0, 0, 2),
        bytes([0xE2, 0]) + struct.pack("<HBB", 0, 0, 0),
        bytes([0xE1, 0xFF, 8, 0]) + struct.pack("<I", measure),
        bytes([0xE1, 0xFF, 8, 0]) + struct.pack("<I", measure + 8),
        bytes([0xE0, 0x10]) + struct.pack("<HHBB", 0, 0, 1, 0),
    ]  # fmt: skip


def keyed(measure: int, shadow: int) -> list[bytes | str | Auth]:
    """The runtime's scheme: the UNLOCK keys the session; then what the keyed host sends
    (heartbeat, write, reads up to the largest tagged answer and one past it), a replay and
    a corrupted tag (both refused), and a plain write (refused); two authenticated commands
    a datagram, the most the transport checks."""
    return [
        "auth_mode", CONNECT, STEP, *unlock(RES_CAL_PAG),
        Auth(HEARTBEAT), Auth(AUTH_DOWNLOAD, 8, shadow, struct.pack("<d", 0.5)), STEP,
        Auth(AUTH_UPLOAD, 235, measure), Auth(AUTH_UPLOAD, 236, measure), STEP,
        Auth(HEARTBEAT, flags=1), Auth(HEARTBEAT, flags=2), STEP,
        bytes([0xED, 8, 0, 0]) + struct.pack("<I", shadow + 8) + struct.pack("<d", 0.25), STEP,
    ]


def sessions(measure: int, shadow: int) -> dict[str, list[bytes | str | Auth]]:
    unlocked = [CONNECT, STEP, *unlock(RES_CAL_PAG), *unlock(RES_DAQ)]
    return {
        "keyed": keyed(measure, shadow),
        "connect": [CONNECT],
        "status": stepped([CONNECT, bytes([0xFD]), bytes([0xFB]), bytes([0xFC]),
                           bytes([0xF4, 8, 0, 0]) + struct.pack("<I", measure), bytes([0xFE])]),
        "calibrate": [*unlocked, bytes([0xF6, 0, 0, 0]) + struct.pack("<I", shadow),
                      bytes([0xF0, 8]) + struct.pack("<d", 0.5),
                      bytes([0xED, 8, 0, 0]) + struct.pack("<I", shadow + 8)
                      + struct.pack("<d", 2.0), STEP, STEP],
        "daq": [*unlocked, *daq_setup(measure), bytes([0xDE, 0x02, 0, 0]), bytes([0xDD, 0x01]),
                bytes([0xDC]), STEP, STEP, STEP],
        "issue9": [*stepped(issue9_packets(measure, measure)), STEP],  # locked: one a datagram
        "issue9_unlocked": [*unlocked, *issue9_packets(measure, measure)[1:], STEP, STEP],
        "every_command": every_command(measure, shadow),
    }  # fmt: skip


def read_ops(binary: Path) -> dict[str, Op]:
    out = subprocess.run([str(binary)], capture_output=True, text=True, check=True, timeout=60,
                         env={**os.environ, "FUZZ_XCP_OPS": "1"}).stdout
    ops = {}
    for line in out.splitlines():
        i, name, kind, code, head, addr, tail = line.split()
        ops[name] = Op(int(i), name, int(kind), int(code), int(head), addr == "1", int(tail))
    return ops


def symbol(binary: Path, name: str) -> int:
    out = subprocess.run(["nm", str(binary)], capture_output=True, text=True, check=True,
                         timeout=60).stdout
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[2] == name:
            return int(parts[0], 16)
    raise SystemExit(f"{binary}: no symbol {name}")


def main() -> None:
    binary, out = Path(sys.argv[1]), Path(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    measure, cal = symbol(binary, "measurements"), symbol(binary, "cal")
    active, shadow = cal + 32, cal + 32 + 8 * 8 + 32  # cal_t: before, active, between, shadow
    enc = Encoder(read_ops(binary), [(measure, 512), (shadow, 64), (active, 64)])
    for name, items in sessions(measure, shadow).items():
        (out / name).write_bytes(enc.program(items))
        (out / f"{name}_stepped").write_bytes(enc.program(stepped(items)))


if __name__ == "__main__":
    main()
