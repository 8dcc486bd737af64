"""Seed corpus for fuzz_xcp: real XCP sessions, addressed at the fuzz binary's own memory.

The harness is built non-PIE, so `nm` gives the addresses the sessions read and write; its
seed random source is fixed (0x5A bytes), so the UNLOCK here carries the valid key and the
fuzzer starts from an unlocked calibration session.
usage: python fuzz/make_seeds.py FUZZ_XCP_BINARY OUT_DIR
"""

from __future__ import annotations

import hashlib
import hmac
import struct
import subprocess
import sys
from pathlib import Path

SECRET = b"sewt-fuzz-secret"
SEED = bytes([0x5A]) * 32


def symbol(binary: Path, name: str) -> int:
    out = subprocess.run(["nm", str(binary)], capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[2] == name:
            return int(parts[0], 16)
    raise SystemExit(f"{binary}: no symbol {name}")


def frame(packet: bytes, ctr: int = 0) -> bytes:
    return struct.pack("<HH", len(packet), ctr) + packet


def fuzz_input(datagrams: list[bytes]) -> bytes:
    return b"".join(struct.pack(">H", len(d)) + d for d in datagrams)


def issue9_packets(small: int, big: int) -> list[bytes]:
    """Issue 9's reproducer, as XCP packets (no transport header): select a list holding one
    4-byte entry at `small`, then fill its ODT with 19 entries of 248 bytes at `big` and start
    it with START_STOP_SYNCH. No unlock. Before the fix: 4,717 bytes copied into the 1,024-byte
    DTO buffer at the next event."""
    return [
        bytes([0xFF, 0x00]),  # CONNECT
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


def sessions(measure: int, shadow: int) -> dict[str, list[bytes]]:
    connect = bytes([0xFF, 0x00])
    key = hmac.new(SECRET, SEED, hashlib.sha256).digest()
    unlock = [frame(bytes([0xF8, 0x00, 0x01])), frame(bytes([0xF7, 32]) + key)]
    return {
        "connect": [frame(connect)],
        "status": [frame(connect), frame(bytes([0xFD])), frame(bytes([0xFB])),
                   frame(bytes([0xFC])),
                   frame(bytes([0xF4, 8, 0, 0]) + struct.pack("<I", measure)),
                   frame(bytes([0xFE]))],
        "calibrate": [frame(connect), *unlock,
                      frame(bytes([0xF6, 0, 0, 0]) + struct.pack("<I", shadow)),
                      frame(bytes([0xF0, 8]) + struct.pack("<d", 0.5)),
                      frame(bytes([0xED, 8, 0, 0]) + struct.pack("<I", shadow + 8)
                            + struct.pack("<d", 2.0)),
                      b"", b""],
        "daq": [frame(connect), frame(bytes([0xD6])),
                frame(bytes([0xD5, 0]) + struct.pack("<H", 1)),
                frame(bytes([0xD4, 0]) + struct.pack("<HB", 0, 1)),
                frame(bytes([0xD3, 0]) + struct.pack("<HBB", 0, 0, 2)),
                frame(bytes([0xE2, 0]) + struct.pack("<HBB", 0, 0, 0)),
                frame(bytes([0xE1, 0xFF, 8, 0]) + struct.pack("<I", measure)),
                frame(bytes([0xE1, 0xFF, 8, 0]) + struct.pack("<I", measure + 8)),
                frame(bytes([0xE0, 0x10]) + struct.pack("<HHBB", 0, 0, 1, 0)),
                frame(bytes([0xDE, 0x02]) + struct.pack("<H", 0)),
                frame(bytes([0xDD, 0x01])), frame(bytes([0xDC])), b"", b"", b""],
    }


def main() -> None:
    binary, out = Path(sys.argv[1]), Path(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    measure = symbol(binary, "measurements")
    shadow = symbol(binary, "cal") + 32 + 8 * 8 + 32  # cal_t: before, active, between
    for name, datagrams in sessions(measure, shadow).items():
        (out / name).write_bytes(fuzz_input(datagrams))
        # one datagram holding every message of the session, as a master may send them
        (out / f"{name}_packed").write_bytes(fuzz_input([b"".join(datagrams)]))


if __name__ == "__main__":
    main()
