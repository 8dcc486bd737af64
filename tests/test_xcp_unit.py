"""The XCP slave core in lockstep (tests/c/xcp_harness.c): no sockets, no clock.

Every command goes in as a real XCP-on-Ethernet datagram (LEN CTR packet) and every answer
is the slave's packet, so these tests pin the protocol bytes, the calibration rules
(lock, bounds, double buffering) and the parser's robustness, deterministically.
"""

from __future__ import annotations

import hashlib
import hmac
import importlib.util
import json
import math
import random
import shutil
import struct
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sewt.codegen.a2l import build_xcp_program
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import Layout

HARNESS_C = Path(__file__).parent / "c" / "xcp_harness.c"
MAKE_SEEDS = Path(__file__).resolve().parent.parent / "fuzz" / "make_seeds.py"
SECRET = bytes(range(1, 33))
ERR_CMD_SYNCH, ERR_CMD_UNKNOWN, ERR_CMD_SYNTAX = 0x00, 0x20, 0x21
ERR_OUT_OF_RANGE, ERR_WRITE_PROTECTED, ERR_ACCESS_DENIED = 0x22, 0x23, 0x24
ERR_ACCESS_LOCKED, ERR_MODE_NOT_VALID, ERR_SEQUENCE, ERR_DAQ_CONFIG = 0x25, 0x27, 0x29, 0x2A
RES_CAL_PAG, RES_DAQ = 0x01, 0x04


def frame(packet: bytes, ctr: int = 0) -> bytes:
    return struct.pack("<HH", len(packet), ctr) + packet


class Harness:
    def __init__(self, exe: Path, secret: bytes = SECRET) -> None:
        self.proc = subprocess.Popen(
            [str(exe), secret.hex()],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        self.regions: dict[str, tuple[int, int]] = {}
        for line in self._until_dot():
            _, name, addr, size = line.split()
            self.regions[name] = (int(addr), int(size))

    def _until_dot(self) -> list[str]:
        assert self.proc.stdout is not None
        out = []
        while True:
            line = self.proc.stdout.readline()
            if line == "":
                raise RuntimeError(f"harness died (exit {self.proc.poll()})")
            if line.strip() == ".":
                return out
            out.append(line.strip())

    def cmd(self, text: str) -> list[str]:
        assert self.proc.stdin is not None
        self.proc.stdin.write(text + "\n")
        self.proc.stdin.flush()
        return self._until_dot()

    def datagram(self, data: bytes) -> list[bytes]:
        return [bytes.fromhex(r[2:]) for r in self.cmd(f"D {data.hex()}") if r.startswith("R")]

    def xcp(self, packet: bytes) -> bytes | None:
        """One command, its one response (None if the slave stayed silent)."""
        res = self.datagram(frame(packet))
        assert len(res) <= 1
        return res[0] if res else None

    def stats(self) -> dict[str, int]:
        (line,) = self.cmd("S")
        return {k: int(v) for k, v in (kv.split("=") for kv in line.split()[1:])}

    def commit(self) -> int:
        (line,) = self.cmd("C")
        return int(line.split()[1])

    # -- helpers in XCP terms ----------------------------------------------------------------

    def connect(self) -> bytes:
        res = self.xcp(b"\xff\x00")
        assert res is not None
        return res

    def unlock(self, secret: bytes = SECRET, resource: int = RES_CAL_PAG) -> bytes | None:
        seed_res = self.xcp(bytes([0xF8, 0x00, resource]))
        assert seed_res is not None and seed_res[0] == 0xFF and seed_res[1] == 32
        key = hmac.new(secret, seed_res[2:34], hashlib.sha256).digest()
        return self.xcp(bytes([0xF7, len(key)]) + key)

    def connect_daq(self) -> None:
        """CONNECT and unlock the DAQ resource (calibration stays locked)."""
        self.connect()
        assert self.unlock(resource=RES_DAQ) == bytes([0xFF, RES_CAL_PAG])

    def upload(self, addr: int, size: int) -> bytes | None:
        return self.xcp(bytes([0xF4, size, 0, 0]) + struct.pack("<I", addr))

    def download(self, addr: int, data: bytes) -> bytes | None:
        return self.xcp(bytes([0xED, len(data), 0, 0]) + struct.pack("<I", addr) + data)

    def read_double(self, region: str, index: int) -> float:
        res = self.upload(self.regions[region][0] + 8 * index, 8)
        assert res is not None and res[0] == 0xFF
        return float(struct.unpack("<d", res[1:9])[0])

    def close(self) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write("Q\n")
        self.proc.stdin.close()
        self.proc.wait(timeout=10)


def err(code: int) -> bytes:
    return bytes([0xFE, code])


def issue9_sequence(small: int, big: int) -> list[bytes]:
    """Issue 9's reproducer packets; one definition, shared with the fuzz seeds."""
    module = sys.modules.get("make_seeds")
    if module is None:
        spec = importlib.util.spec_from_file_location("make_seeds", MAKE_SEEDS)
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules["make_seeds"] = module  # its dataclasses look themselves up there
        spec.loader.exec_module(module)
    return list(module.issue9_packets(small, big))


@pytest.fixture(scope="module")
def built(
    default_lib: ModelLibrary, default_layout: Layout, tmp_path_factory: pytest.TempPathFactory
) -> tuple[Path, list[dict]]:
    layout = default_layout  # generated once per session (tests/conftest.py)
    exe = build_xcp_program(HARNESS_C, layout.gen, tmp_path_factory.mktemp("xcp_unit"))
    manifest = json.loads((layout.gen / "manifest.json").read_text())
    return exe, list(manifest["blocks"]["model"]["params"])


@pytest.fixture
def h(built: tuple[Path, list[dict]]) -> Iterator[Harness]:
    harness = Harness(built[0])
    yield harness
    harness.close()


@pytest.fixture
def params(built: tuple[Path, list[dict]]) -> list[dict]:
    return built[1]


# ---- HMAC-SHA256 against Python's hmac --------------------------------------------------------


@pytest.mark.parametrize("key_len", [0, 1, 32, 63, 64, 65, 200])
@pytest.mark.parametrize("msg_len", [0, 1, 32, 55, 56, 63, 64, 65, 119, 1000])
def test_hmac_sha256_matches_python(h: Harness, key_len: int, msg_len: int) -> None:
    rng = random.Random(key_len * 7919 + msg_len)
    key = bytes(rng.randrange(256) for _ in range(key_len))
    msg = bytes(rng.randrange(256) for _ in range(msg_len))
    (line,) = h.cmd(f"H {key.hex() or '-'} {msg.hex() or '-'}")
    assert line == "H " + hmac.new(key, msg, hashlib.sha256).hexdigest()


# ---- session ----------------------------------------------------------------------------------


def test_connect_response_declares_resources_and_sizes(h: Harness) -> None:
    res = h.connect()
    assert res[0] == 0xFF
    assert res[1] == 0x05  # CAL/PAG and DAQ
    assert res[2] & 0x01 == 0  # Intel byte order
    assert res[3] == 252 and struct.unpack("<H", res[4:6])[0] == 1024
    status = h.xcp(b"\xfd")
    assert status is not None and status[2] == 0x05  # CAL/PAG and DAQ locked at start


def test_disconnected_slave_is_silent_and_counts(h: Harness) -> None:
    assert h.xcp(b"\xfd") is None
    assert h.upload(h.regions["signals"][0], 8) is None
    assert h.stats()["rx_unconnected"] == 2


def test_synch_answers_err_cmd_synch(h: Harness) -> None:
    h.connect()
    assert h.xcp(b"\xfc") == err(ERR_CMD_SYNCH)


# ---- memory access ----------------------------------------------------------------------------


def test_upload_reads_registered_memory(h: Harness) -> None:
    h.connect()
    assert [h.read_double("signals", i) for i in range(4)] == [1.5, -2.25, 3.0, 4.0]
    addr = h.regions["signals"][0]
    assert h.xcp(b"\xf6\x00\x00\x00" + struct.pack("<I", addr + 8)) == b"\xff"  # SET_MTA
    res = h.xcp(b"\xf5\x10")  # UPLOAD 16 from the MTA, which then moves on
    assert res is not None and struct.unpack("<dd", res[1:]) == (-2.25, 3.0)
    res = h.xcp(b"\xf5\x08")
    assert res is not None and struct.unpack("<d", res[1:])[0] == 4.0


def _covered(h: Harness, addr: int, size: int) -> bool:
    """Every byte inside some registered area (the slave's rule)."""
    areas = [(a, a + n) for a, n in h.regions.values()]
    return all(any(lo <= b < hi for lo, hi in areas) for b in range(addr, addr + size))


@pytest.mark.parametrize(
    "where",
    ["below", "straddle_end", "gap", "wrap", "null", "size_zero", "too_big", "ext1"],
)
def test_upload_outside_regions_is_denied(h: Harness, where: str) -> None:
    h.connect()
    base, size = h.regions["signals"]
    cases = {
        "below": (base - 8, 8, 0, ERR_ACCESS_DENIED),
        "straddle_end": (base + size - 4, 8, 0, ERR_ACCESS_DENIED),
        "gap": (0x1000, 4, 0, ERR_ACCESS_DENIED),
        "wrap": (0xFFFFFFFC, 8, 0, ERR_ACCESS_DENIED),
        "null": (0, 1, 0, ERR_ACCESS_DENIED),
        "size_zero": (base, 0, 0, ERR_OUT_OF_RANGE),
        "too_big": (base, 252, 0, ERR_OUT_OF_RANGE),
        "ext1": (base, 8, 1, ERR_OUT_OF_RANGE),
    }
    addr, n, ext, code = cases[where]
    if code == ERR_ACCESS_DENIED and _covered(h, addr, n):
        pytest.skip("the linker placed another registered area right there")
    assert h.xcp(bytes([0xF4, n, 0, ext]) + struct.pack("<I", addr)) == err(code)


def test_upload_across_touching_areas(h: Harness) -> None:
    """Two regions that touch are one piece of memory: a read (or an ODT entry merged by
    the master) may cross from one into the other; a byte outside both may not."""
    h.connect()
    base, size = h.regions["split"]
    res = h.upload(base, size)
    assert res is not None and struct.unpack("<4d", res[1:]) == (10.0, 20.0, 30.0, 40.0)
    res = h.upload(base + 12, 8)  # straddles the seam between the halves
    assert res is not None and res[0] == 0xFF
    if not _covered(h, base + size, 1):
        assert h.upload(base + size - 4, 8) == err(ERR_ACCESS_DENIED)


# ---- calibration ------------------------------------------------------------------------------


def test_write_without_unlock_is_rejected(h: Harness, params: list[dict]) -> None:
    h.connect()
    shadow = h.regions["shadow"][0]
    before = h.read_double("active", 0)
    assert h.download(shadow, struct.pack("<d", 0.01)) == err(ERR_ACCESS_LOCKED)
    assert h.commit() == 0
    assert h.read_double("active", 0) == before == params[0]["value"]
    assert h.stats()["writes_rejected"] == 1


def test_unlocked_write_takes_effect_only_at_the_step_boundary(
    h: Harness, params: list[dict]
) -> None:
    h.connect()
    assert h.unlock() == bytes([0xFF, RES_DAQ])  # protection status: only DAQ still locked
    k = next(i for i, p in enumerate(params) if p["name"] == "k_rate_1_s")
    shadow = h.regions["shadow"][0] + 8 * k
    assert h.download(shadow, struct.pack("<d", 8.25)) == b"\xff"
    assert h.read_double("shadow", k) == 8.25  # UPLOAD of the characteristic: pending value
    assert h.read_double("active", k) == params[k]["value"]  # the model still sees the old
    assert h.commit() == 1
    assert h.read_double("active", k) == 8.25
    assert h.commit() == 0  # nothing new: no copy


def test_multi_parameter_write_is_all_or_nothing(h: Harness, params: list[dict]) -> None:
    h.connect()
    h.unlock()
    z = next(i for i, p in enumerate(params) if p["name"] == "zeta")
    good = struct.pack("<d", 1.0)
    bad = struct.pack("<d", params[z + 1]["hi"] * 2 + 1)
    assert h.download(h.regions["shadow"][0] + 8 * z, good + bad) == err(ERR_OUT_OF_RANGE)
    assert h.commit() == 0
    assert h.read_double("shadow", z) == params[z]["value"]


@pytest.mark.parametrize("value", ["above", "below", "nan", "inf"])
def test_out_of_bounds_value_is_rejected(h: Harness, params: list[dict], value: str) -> None:
    h.connect()
    h.unlock()
    i = next(i for i, p in enumerate(params) if p["name"] == "flap_limit_rad")
    lo, hi = params[i]["lo"], params[i]["hi"]
    v = {"above": math.nextafter(hi, math.inf), "below": math.nextafter(lo, -math.inf)}.get(
        value, math.nan if value == "nan" else math.inf
    )
    assert h.download(h.regions["shadow"][0] + 8 * i, struct.pack("<d", v)) == err(ERR_OUT_OF_RANGE)
    assert h.commit() == 0
    # the bounds themselves are inside
    assert h.download(h.regions["shadow"][0] + 8 * i, struct.pack("<d", hi)) == b"\xff"


@pytest.mark.parametrize("case", ["partial_double", "misaligned", "measurement", "past_end"])
def test_writes_outside_whole_parameters_are_refused(h: Harness, case: str) -> None:
    h.connect()
    h.unlock()
    shadow, size = h.regions["shadow"]
    addr, data, code = {
        "partial_double": (shadow, b"\x00" * 4, ERR_ACCESS_DENIED),
        "misaligned": (shadow + 4, b"\x00" * 8, ERR_ACCESS_DENIED),
        "measurement": (h.regions["signals"][0], struct.pack("<d", 1.0), ERR_ACCESS_DENIED),
        "past_end": (shadow + size - 8, b"\x00" * 16, ERR_ACCESS_DENIED),
    }[case]
    assert h.download(addr, data) == err(code)
    assert h.commit() == 0


def _wrong_unlock(h: Harness, secret: bytes, resource: int = RES_CAL_PAG) -> list[bytes]:
    """A wrong key: every message the slave sends in answer to the UNLOCK."""
    seed_res = h.xcp(bytes([0xF8, 0x00, resource]))
    assert seed_res is not None and seed_res[0] == 0xFF
    key = hmac.new(secret, seed_res[2:34], hashlib.sha256).digest()
    return h.datagram(frame(bytes([0xF7, len(key)]) + key))


def test_wrong_key_keeps_calibration_locked_and_ends_the_session(h: Harness) -> None:
    """The answer, then EV_SESSION_TERMINATED (FD 07): the slave ends the session, and
    tells the master before it does (issue 10 item 10)."""
    h.connect()
    assert _wrong_unlock(h, b"not the deployed secret") == [err(ERR_ACCESS_LOCKED), b"\xfd\x07"]
    assert h.xcp(b"\xfd") is None  # disconnected: silent
    h.connect()
    status = h.xcp(b"\xfd")
    assert status is not None and status[2] == 0x05
    assert h.download(h.regions["shadow"][0], struct.pack("<d", 0.01)) == err(ERR_ACCESS_LOCKED)
    assert h.stats()["unlock_failures"] == 1


def test_seed_is_single_use_and_unlock_needs_one(h: Harness) -> None:
    h.connect()
    assert h.xcp(b"\xf7\x20" + b"\x00" * 32) == err(ERR_SEQUENCE)
    seed_res = h.xcp(b"\xf8\x00\x01")
    assert seed_res is not None
    key = hmac.new(SECRET, seed_res[2:34], hashlib.sha256).digest()
    assert h.xcp(bytes([0xF7, 32]) + key) == bytes([0xFF, RES_DAQ])  # DAQ still locked
    assert h.xcp(bytes([0xF7, 32]) + key) == err(ERR_SEQUENCE)  # replay: no seed outstanding
    assert h.xcp(b"\xf8\x00\x01") == b"\xff\x00"  # unlocked: seed length 0


def test_key_in_two_unlock_parts(h: Harness) -> None:
    h.connect()
    seed_res = h.xcp(b"\xf8\x00\x01")
    assert seed_res is not None
    key = hmac.new(SECRET, seed_res[2:34], hashlib.sha256).digest()
    assert h.xcp(bytes([0xF7, 32]) + key[:20]) == b"\xff\x05"
    assert h.xcp(bytes([0xF7, 12]) + key[20:]) == bytes([0xFF, RES_DAQ])


# ---- malformed input --------------------------------------------------------------------------


def test_malformed_datagrams_are_counted_and_ignored(h: Harness) -> None:
    h.connect()
    cases = [
        b"\x01",  # shorter than a header
        b"\x01\x00\x00",
        b"\x00\x00\x00\x00",  # LEN 0
        b"\x10\x00\x00\x00\xfd",  # LEN past the datagram's end
        b"\xff\xff\x00\x00" + b"\xfd" * 8,
    ]
    for data in cases:
        assert h.datagram(data) == []
    assert h.stats()["rx_malformed"] == len(cases)
    assert h.xcp(b"\xfd") is not None  # still serving


def test_framing_errors_after_a_good_packet(h: Harness) -> None:
    h.connect()
    # a good GET_STATUS, then garbage: the first is answered, the rest dropped and counted
    res = h.datagram(frame(b"\xfd") + b"\x09\x00\x00\x00\xfd")
    assert len(res) == 1 and res[0][0] == 0xFF
    res = h.datagram(frame(b"\xfd") + b"\x01\x00")  # stray bytes after the last message
    assert len(res) == 1
    assert h.stats()["rx_malformed"] == 2


def test_two_packets_in_one_datagram_are_both_answered(h: Harness) -> None:
    h.connect()
    h.unlock()
    res = h.datagram(frame(b"\xfd", 1) + frame(b"\xfb", 2))
    assert [r[0] for r in res] == [0xFF, 0xFF] and len(res[1]) == 8


def test_a_locked_session_gets_one_answer_per_datagram(h: Harness) -> None:
    """Before any unlock the master may be a spoofed source: a datagram packed with UPLOADs
    must not reflect one 252-byte answer per 6-byte message at someone else."""
    upload = bytes([0xF4, 248, 0, 0]) + struct.pack("<I", h.regions["active"][0])
    res = h.datagram(frame(b"\xff\x00") + frame(upload) * 200)
    assert len(res) == 1 and res[0][0] == 0xFF  # CONNECT only
    res = h.datagram(frame(upload) * 200)
    assert len(res) == 1 and len(res[0]) == 249
    assert h.stats()["rx_locked_cut"] == 2
    h.unlock(resource=RES_DAQ)  # a master that read the seed receives what it is sent
    assert len(h.datagram(frame(upload) * 5)) == 5


@pytest.mark.parametrize(
    "packet,code",
    [
        (b"\x00", ERR_CMD_UNKNOWN),
        (b"\xc0\x01", ERR_CMD_UNKNOWN),
        (b"\xf1", ERR_CMD_SYNTAX),  # USER_CMD without its sub-command
        (b"\xf6\x00\x00", ERR_CMD_SYNTAX),  # SET_MTA without an address
        (b"\xf8", ERR_CMD_SYNTAX),  # GET_SEED without mode/resource
        (b"\xed\x08\x00\x00\x00\x00\x00\x00\x00", ERR_CMD_SYNTAX),  # 8 announced, 1 there
        (b"\xf0\x08\x00", ERR_CMD_SYNTAX),  # DOWNLOAD: 8 announced, 1 there
        (b"\xfd" * 253, ERR_CMD_SYNTAX),  # longer than MAX_CTO
    ],
)
def test_bad_commands_get_the_proper_error(h: Harness, packet: bytes, code: int) -> None:
    h.connect()
    assert h.xcp(packet) == err(code)
    s = h.stats()
    assert s["cmd_unknown"] + s["cmd_syntax"] == 1


@settings(
    max_examples=300,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(st.lists(st.binary(min_size=0, max_size=300), min_size=1, max_size=8))
def test_random_datagrams_never_break_the_slave(
    built: tuple[Path, list[dict]], datagrams: list[bytes]
) -> None:
    """After anything at all, unlocked, the slave still answers and every active parameter
    is still inside its bounds (garbage must never reach the model)."""
    h = Harness(built[0])  # a fresh slave per example
    try:
        h.connect()
        h.unlock()
        for data in datagrams:
            h.datagram(data)
            h.datagram(frame(data[:252]))  # the same bytes as a well-framed packet
            h.commit()
        h.connect()
        assert h.xcp(b"\xfd") is not None
        for i, p in enumerate(built[1]):
            assert p["lo"] <= h.read_double("active", i) <= p["hi"], p["name"]
    finally:
        h.close()


def test_random_writes_never_leave_bounds(h: Harness, params: list[dict]) -> None:
    rng = random.Random(5)
    h.connect()
    h.unlock()
    shadow = h.regions["shadow"][0]
    for _ in range(400):
        i = rng.randrange(len(params))
        n = rng.choice([1, 1, 2, 3])
        vals = [
            rng.choice([rng.uniform(-1e13, 1e13), rng.uniform(-2, 2), math.nan]) for _ in "x" * n
        ]
        h.download(shadow + 8 * i, struct.pack(f"<{n}d", *vals))
        h.commit()
    for i, p in enumerate(params):
        assert p["lo"] <= h.read_double("active", i) <= p["hi"], p["name"]
    assert h.stats()["writes_accepted"] > 0 and h.stats()["writes_rejected"] > 0


# ---- DAQ --------------------------------------------------------------------------------------


def _daq_setup(h: Harness, entries: list[tuple[int, int]]) -> None:
    assert h.xcp(b"\xd6") == b"\xff"  # FREE_DAQ
    assert h.xcp(b"\xd5\x00" + struct.pack("<H", 1)) == b"\xff"  # ALLOC_DAQ 1
    assert h.xcp(b"\xd4\x00" + struct.pack("<H", 0) + b"\x01") == b"\xff"  # ALLOC_ODT 0, 1
    assert h.xcp(b"\xd3\x00" + struct.pack("<H", 0) + bytes([0, len(entries)])) == b"\xff"
    assert h.xcp(b"\xe2\x00" + struct.pack("<H", 0) + b"\x00\x00") == b"\xff"  # SET_DAQ_PTR
    for addr, size in entries:
        assert h.xcp(bytes([0xE1, 0xFF, size, 0]) + struct.pack("<I", addr)) == b"\xff"
    mode = b"\xe0\x10" + struct.pack("<HH", 0, 0) + b"\x01\x00"  # timestamps, event 0
    assert h.xcp(mode) == b"\xff"


def test_daq_list_samples_on_the_event_with_timestamp(h: Harness) -> None:
    h.connect_daq()
    sig, cnt = h.regions["signals"][0], h.regions["counter"][0]
    _daq_setup(h, [(cnt, 4), (sig + 8, 8), (sig, 16)])
    assert h.xcp(b"\xde\x02" + struct.pack("<H", 0)) == b"\xff\x00"  # select, FIRST_PID 0
    assert h.xcp(b"\xdd\x01") == b"\xff"  # START_STOP_SYNCH start selected
    status = h.xcp(b"\xfd")
    assert status is not None and status[1] & 0x40  # DAQ running
    dtos = [bytes.fromhex(r[2:]) for r in h.cmd("E 123456789") if r.startswith("R")]
    assert len(dtos) == 1
    pid, ts = dtos[0][0], struct.unpack("<I", dtos[0][1:5])[0]
    assert pid == 0 and ts == 123456  # microseconds
    assert struct.unpack("<Iddd", dtos[0][5:]) == (7, -2.25, 1.5, -2.25)
    assert h.xcp(b"\xdd\x00") == b"\xff"  # stop all
    assert [r for r in h.cmd("E 2000000") if r.startswith("R")] == []


def test_two_odts_two_lists_one_timestamp_each(h: Harness) -> None:
    h.connect_daq()
    sig, cnt = h.regions["signals"][0], h.regions["counter"][0]
    assert h.xcp(b"\xd6") == b"\xff"
    assert h.xcp(b"\xd5\x00\x02\x00") == b"\xff"  # 2 lists
    assert h.xcp(b"\xd4\x00\x00\x00\x02") == b"\xff"  # list 0: 2 ODTs (PIDs 0, 1)
    assert h.xcp(b"\xd4\x00\x01\x00\x01") == b"\xff"  # list 1: 1 ODT (PID 2)
    for daq, odt in ((0, 0), (0, 1), (1, 0)):
        assert h.xcp(b"\xd3\x00" + struct.pack("<HBB", daq, odt, 1)) == b"\xff"
    for daq, odt, addr, n in ((0, 0, cnt, 4), (0, 1, sig, 8), (1, 0, sig + 24, 8)):
        assert h.xcp(b"\xe2\x00" + struct.pack("<HBB", daq, odt, 0)) == b"\xff"
        assert h.xcp(bytes([0xE1, 0xFF, n, 0]) + struct.pack("<I", addr)) == b"\xff"
    for daq, prescaler in ((0, 1), (1, 2)):
        mode = b"\xe0\x10" + struct.pack("<HHBB", daq, 0, prescaler, 0)
        assert h.xcp(mode) == b"\xff"
    assert h.xcp(b"\xde\x02\x00\x00") == b"\xff\x00"  # FIRST_PID 0
    assert h.xcp(b"\xde\x02\x01\x00") == b"\xff\x02"  # FIRST_PID 2
    assert h.xcp(b"\xdd\x01") == b"\xff"
    first = [bytes.fromhex(r[2:]) for r in h.cmd("E 5000") if r.startswith("R")]
    assert [d[0] for d in first] == [0, 1]  # list 1 has prescaler 2: not this time
    assert len(first[0]) == 1 + 4 + 4 and len(first[1]) == 1 + 8  # timestamp in ODT 0 only
    second = [bytes.fromhex(r[2:]) for r in h.cmd("E 6000") if r.startswith("R")]
    assert [d[0] for d in second] == [0, 1, 2]
    assert struct.unpack("<Id", second[2][1:])[0] == 6  # PID 2: timestamp (us), then 4.0
    assert struct.unpack("<d", second[2][5:])[0] == 4.0


def test_daq_allocation_order_is_enforced(h: Harness) -> None:
    h.connect_daq()
    assert h.xcp(b"\xd6") == b"\xff"
    assert h.xcp(b"\xd4\x00\x00\x00\x01") == err(ERR_SEQUENCE)  # ALLOC_ODT before ALLOC_DAQ
    assert h.xcp(b"\xd5\x00\x09\x00") == bytes([0xFE, 0x30])  # more lists than exist
    assert h.xcp(b"\xd5\x00\x01\x00") == b"\xff"
    assert h.xcp(b"\xd3\x00\x00\x00\x00\x01") == err(ERR_SEQUENCE)  # entries before ODTs
    assert h.xcp(b"\xd4\x00\x00\x00\x41") == bytes([0xFE, 0x30])  # > 64 ODTs
    assert h.xcp(b"\xd4\x00\x01\x00\x01") == err(ERR_OUT_OF_RANGE)  # no list 1
    assert h.xcp(b"\xd4\x00\x00\x00\x01") == b"\xff"
    assert h.xcp(b"\xd5\x00\x01\x00") == err(ERR_SEQUENCE)  # ALLOC_DAQ after ODTs


def test_write_daq_checks_addresses_and_modes(h: Harness) -> None:
    h.connect_daq()
    assert h.xcp(b"\xd6") == b"\xff"
    assert h.xcp(b"\xe1\xff\x04\x00" + struct.pack("<I", h.regions["counter"][0])) == err(
        ERR_SEQUENCE
    )  # no DAQ pointer yet
    assert h.xcp(b"\xd5\x00\x01\x00") == b"\xff"
    assert h.xcp(b"\xd4\x00\x00\x00\x01") == b"\xff"
    assert h.xcp(b"\xd3\x00\x00\x00\x00\x01") == b"\xff"
    assert h.xcp(b"\xe2\x00\x00\x00\x00\x00") == b"\xff"
    assert h.xcp(b"\xe1\xff\x04\x00" + struct.pack("<I", 0x1000)) == err(ERR_ACCESS_DENIED)
    assert h.xcp(b"\xe1\x03\x04\x00" + struct.pack("<I", h.regions["counter"][0])) == err(
        ERR_OUT_OF_RANGE
    )  # bit entries are not supported
    assert h.xcp(b"\xe1\xff\x04\x00" + struct.pack("<I", h.regions["counter"][0])) == b"\xff"
    assert h.xcp(b"\xe1\xff\x04\x00" + struct.pack("<I", h.regions["counter"][0])) == err(
        ERR_OUT_OF_RANGE
    )  # past the ODT's last entry
    stim = b"\xe0\x02" + struct.pack("<HH", 0, 0) + b"\x01\x00"
    assert h.xcp(stim) == err(ERR_MODE_NOT_VALID)
    assert h.xcp(b"\xe0\x10" + struct.pack("<HH", 0, 5) + b"\x01\x00") == err(ERR_OUT_OF_RANGE)


MAX_DTO = 1024
ERR_DAQ_ACTIVE = 0x11
SELECT, SYNCH_START = b"\xde\x02\x00\x00", b"\xdd\x01"


def _write_daq(h: Harness, addr: int, size: int) -> bytes | None:
    return h.xcp(bytes([0xE1, 0xFF, size, 0]) + struct.pack("<I", addr))


def _set_ptr(h: Harness, odt: int, entry: int, daq: int = 0) -> None:
    assert h.xcp(b"\xe2\x00" + struct.pack("<HBB", daq, odt, entry)) == b"\xff"


def _alloc(h: Harness, odts: int, entries: int) -> None:
    """One list of `odts` ODTs of `entries` entries each, on event 0 with timestamps."""
    assert h.xcp(b"\xd6") == b"\xff"
    assert h.xcp(b"\xd5\x00\x01\x00") == b"\xff"
    assert h.xcp(b"\xd4\x00\x00\x00" + bytes([odts])) == b"\xff"
    for k in range(odts):
        assert h.xcp(b"\xd3\x00\x00\x00" + bytes([k, entries])) == b"\xff"
    assert h.xcp(b"\xe0\x10" + struct.pack("<HHBB", 0, 0, 1, 0)) == b"\xff"


def _event(h: Harness, ts_ns: int = 1000) -> list[bytes]:
    return [bytes.fromhex(r[2:]) for r in h.cmd(f"E {ts_ns}") if r.startswith("R")]


def _start(h: Harness, path: str) -> None:
    if path == "start":
        assert h.xcp(b"\xde\x01\x00\x00") == b"\xff\x00"
    else:
        assert h.xcp(SELECT) == b"\xff\x00"
        assert h.xcp(SYNCH_START) == b"\xff"


@pytest.mark.parametrize("odt", [0, 1])  # the first ODT carries the 4-byte timestamp
def test_write_daq_refuses_what_would_not_fit_in_one_dto(h: Harness, odt: int) -> None:
    """The size invariant at the write: an ODT is at most MAX_DTO bytes on the wire, checked
    when the entry is written (rewriting an entry counts its new size only)."""
    h.connect_daq()
    active = h.regions["active"][0]  # 248 bytes, the largest entry
    _alloc(h, 2, 6)
    _set_ptr(h, odt, 0)
    room = MAX_DTO - 1 - (4 if odt == 0 else 0)
    for _ in range(4):
        assert _write_daq(h, active, 248) == b"\xff"
    assert _write_daq(h, active, room - 4 * 248) == b"\xff"  # exactly full
    assert _write_daq(h, active, 1) == err(ERR_DAQ_CONFIG)  # one byte more
    _set_ptr(h, odt, 4)
    assert _write_daq(h, active, room - 4 * 248 + 1) == err(ERR_DAQ_CONFIG)
    _set_ptr(h, odt, 0)
    assert _write_daq(h, active, 248) == b"\xff"  # same size again: still fits
    _start(h, "start")
    dtos = _event(h)
    assert [len(d) for d in dtos] == ([MAX_DTO, 1] if odt == 0 else [5, MAX_DTO])


@pytest.mark.parametrize("path", ["start", "select_synch"])
def test_no_start_path_runs_an_odt_larger_than_a_dto(h: Harness, path: str) -> None:
    h.connect_daq()
    active, size = h.regions["active"][0], 248  # 248 bytes (the largest entry); 5 exceed MAX_DTO
    _alloc(h, 1, 5)
    _set_ptr(h, 0, 0)
    assert [_write_daq(h, active, size) for _ in range(5)] == [b"\xff"] * 4 + [
        err(ERR_DAQ_CONFIG)
    ]
    _start(h, path)
    assert [len(d) for d in _event(h)] == [5 + 4 * 248]


def test_the_issue_9_sequence_is_refused_and_streams_what_was_selected(h: Harness) -> None:
    """Issue 9: select a list holding one small entry, then fill it with 19 x 248 bytes and
    start it with START_STOP_SYNCH (pyxcp's path). With the DAQ resource unlocked (memory
    safety must not depend on the key), every write after the select is refused and the list
    runs as it was when selected."""
    packets = issue9_sequence(h.regions["counter"][0], h.regions["active"][0])
    h.connect_daq()
    answers = [h.xcp(p) for p in packets[1:]]
    assert answers[:9] == [b"\xff"] * 7 + [b"\xff\x00", b"\xff"]  # select: FIRST_PID 0
    assert answers[9:28] == [err(ERR_DAQ_ACTIVE)] * 19
    assert answers[28:] == [b"\xff"]  # SYNCH starts the list as selected
    assert _event(h) == [b"\x00" + struct.pack("<II", 1, 7)]  # PID, timestamp, counter


def test_the_issue_9_sequence_without_the_key_is_locked_out(h: Harness) -> None:
    packets = issue9_sequence(h.regions["counter"][0], h.regions["active"][0])
    answers = [h.xcp(p) for p in packets]
    assert answers[0] is not None and answers[0][0] == 0xFF  # CONNECT
    assert answers[1:] == [err(ERR_ACCESS_LOCKED)] * (len(packets) - 1)
    assert _event(h) == []


DAQ_INFO = [b"\xdc", b"\xda", b"\xd9", b"\xd7\x00\x00\x00"]
DAQ_CONFIG = [
    b"\xd6", b"\xd5\x00\x01\x00", b"\xd4\x00\x00\x00\x01", b"\xd3\x00\x00\x00\x00\x01",
    b"\xe2\x00\x00\x00\x00\x00", b"\xe1\xff\x04\x00\x00\x00\x00\x00",
    b"\xe0\x10\x00\x00\x00\x00\x01\x00", b"\xde\x01\x00\x00", b"\xde\x02\x00\x00",
    b"\xdd\x01", b"\xdd\x00",
]  # fmt: skip


def test_daq_needs_the_daq_resource_unlocked(h: Harness) -> None:
    """Issue 10 item 16: only the read-only DAQ info commands are open before seed & key for
    the DAQ resource; unlocking calibration does not unlock DAQ; a new session relocks."""
    h.connect()
    assert all(h.xcp(c) == err(ERR_ACCESS_LOCKED) for c in DAQ_CONFIG)
    assert all((r := h.xcp(c)) is not None and r[0] == 0xFF for c in DAQ_INFO)
    assert h.unlock() == bytes([0xFF, RES_DAQ])
    assert h.xcp(b"\xd6") == err(ERR_ACCESS_LOCKED)
    assert h.unlock(resource=RES_DAQ) == b"\xff\x00"
    assert h.xcp(b"\xd6") == b"\xff"
    assert h.xcp(b"\xfe") == b"\xff"  # DISCONNECT
    h.connect()
    status = h.xcp(b"\xfd")
    assert status is not None and status[2] == 0x05
    assert h.xcp(b"\xd6") == err(ERR_ACCESS_LOCKED)


def test_a_wrong_daq_key_ends_the_session(h: Harness) -> None:
    h.connect()
    assert _wrong_unlock(h, b"guess", RES_DAQ) == [err(ERR_ACCESS_LOCKED), b"\xfd\x07"]
    assert h.xcp(b"\xfd") is None
    assert h.stats()["unlock_failures"] == 1


def test_a_list_started_twice_still_sends_its_odts_once_per_event(h: Harness) -> None:
    """The DTO rate is what the configured lists need: each running list sends each of its
    ODTs once per event, however it was started and however often."""
    h.connect_daq()
    _alloc(h, 3, 1)
    for k in range(3):
        _set_ptr(h, k, 0)
        assert _write_daq(h, h.regions["counter"][0], 4) == b"\xff"
    _start(h, "start")
    _start(h, "start")
    _start(h, "select_synch")
    for ts in (1000, 2000, 3000):
        assert [d[0] for d in _event(h, ts)] == [0, 1, 2]


@pytest.mark.parametrize("freeze", ["selected", "running"])
def test_a_selected_or_running_list_cannot_change(h: Harness, freeze: str) -> None:
    h.connect_daq()
    counter = h.regions["counter"][0]
    _alloc(h, 1, 2)
    assert h.xcp(b"\xd4\x00\x00\x00\x01") == err(ERR_SEQUENCE)  # no second ALLOC_ODT
    _set_ptr(h, 0, 0)
    assert _write_daq(h, counter, 4) == b"\xff"
    assert h.xcp(SELECT if freeze == "selected" else b"\xde\x01\x00\x00") == b"\xff\x00"
    assert _write_daq(h, counter, 4) == err(ERR_DAQ_ACTIVE)
    stop = b"\xde\x00\x00\x00"  # START_STOP_DAQ_LIST stop: deselects too
    assert h.xcp(stop) == b"\xff\x00"
    assert _write_daq(h, counter, 4) == b"\xff"


def test_entries_cannot_be_allocated_into_a_selected_list(h: Harness) -> None:
    h.connect_daq()
    assert h.xcp(b"\xd6") == b"\xff"
    assert h.xcp(b"\xd5\x00\x01\x00") == b"\xff"
    assert h.xcp(b"\xd4\x00\x00\x00\x02") == b"\xff"
    assert h.xcp(b"\xd3\x00\x00\x00\x00\x01") == b"\xff"  # ODT 0 only; ODT 1 empty
    assert h.xcp(b"\xe0\x10" + struct.pack("<HHBB", 0, 0, 1, 0)) == b"\xff"
    assert h.xcp(SELECT) == b"\xff\x00"
    assert h.xcp(b"\xd3\x00\x00\x00\x01\x14") == err(ERR_DAQ_ACTIVE)
    assert h.xcp(b"\xdd\x00") == b"\xff"  # SYNCH stop all: the selection is gone
    assert h.xcp(b"\xd3\x00\x00\x00\x01\x14") == b"\xff"


def test_send_odt_bounds_its_copy_whatever_the_list_says(h: Harness) -> None:
    """Defence in depth: an ODT past MAX_DTO (set behind the protocol's back, which no
    command can do) is dropped and counted, never copied past the DTO buffer."""
    h.connect_daq()
    _alloc(h, 1, 1)
    _set_ptr(h, 0, 0)
    assert _write_daq(h, h.regions["counter"][0], 4) == b"\xff"
    _start(h, "select_synch")
    assert h.cmd("P 0 20 248") == ["P ok"]
    assert _event(h) == []
    assert h.stats()["dto_dropped"] == 1
    assert h.cmd("P 0 4 248") == ["P ok"]  # 5 + 992 = 997 bytes: fits
    assert [len(d) for d in _event(h)] == [997]


def test_daq_info_commands(h: Harness) -> None:
    h.connect()
    proc = h.xcp(b"\xda")
    assert proc is not None and proc[1] & 0x11 == 0x11  # dynamic, timestamps
    res = h.xcp(b"\xd9")
    assert res is not None and res[5] == 0x3C  # 4-byte fixed timestamp, 1 us
    ev = h.xcp(b"\xd7\x00\x00\x00")
    assert ev is not None and (ev[4], ev[5]) == (1, 6)  # 1 x 1 ms
    clock = h.xcp(b"\xdc")
    assert clock is not None and len(clock) == 8


# ---- link supervision -------------------------------------------------------------------------


def test_a_silent_master_keeps_its_session(h: Harness) -> None:
    """Silence alone ends nothing (issue 10): only a supervised (keyed, heartbeating)
    session can be lost, which tests/test_xcp.py shows with the session key."""
    assert h.cmd("T 1000000000") == ["L 0"]  # not connected: nothing to lose
    h.connect()  # at t = 0
    assert h.cmd("T 100000001") == ["L 0"]  # silent past the link timeout
    status = h.xcp(b"\xfd")
    assert status is not None and status[:1] == b"\xff"  # still connected


# ---- the C itself -----------------------------------------------------------------------------


def _mutations(rng: random.Random, n: int) -> Iterator[bytes]:
    """Valid commands with random bytes changed, lengths cut or grown: near-misses reach
    deeper into the parser than pure noise."""
    valid = [
        b"\xff\x00", b"\xfd", b"\xfb", b"\xf8\x00\x01", b"\xf7\x20" + bytes(32),
        b"\xf6\x00\x00\x00\x00\x10\x40\x00", b"\xf5\x08", b"\xf4\x08\x00\x00\x00\x10\x40\x00",
        b"\xf0\x08" + bytes(8), b"\xed\x08\x00\x00\x00\x10\x40\x00" + bytes(8), b"\xd6",
        b"\xd5\x00\x02\x00", b"\xd4\x00\x00\x00\x03", b"\xd3\x00\x00\x00\x00\x05",
        b"\xe2\x00\x00\x00\x00\x00", b"\xe1\xff\x08\x00\x00\x10\x40\x00",
        b"\xe0\x10\x00\x00\x00\x00\x01\x00", b"\xde\x01\x00\x00", b"\xdd\x01", b"\xdc",
        b"\xda", b"\xd9", b"\xd7\x00\x00\x00",
    ]  # fmt: skip
    for _ in range(n):
        p = bytearray(rng.choice(valid))
        for _ in range(rng.randrange(3)):
            p[rng.randrange(len(p))] = rng.randrange(256)
        if rng.random() < 0.2:
            p = p[: rng.randrange(len(p) + 1)]
        if rng.random() < 0.1:
            p += bytes(rng.randrange(256) for _ in range(rng.randrange(300)))
        ln = len(p) if rng.random() < 0.9 else rng.randrange(65536)
        yield struct.pack("<HH", ln & 0xFFFF, 0) + bytes(p)


@pytest.fixture(scope="module")
def asan_exe(
    default_lib: ModelLibrary, default_layout: Layout, tmp_path_factory: pytest.TempPathFactory
) -> Path:
    """The harness built with AddressSanitizer + UBSan, every report fatal."""
    if shutil.which("cc") is None:
        pytest.skip("no C compiler")
    return build_xcp_program(
        HARNESS_C,
        default_layout.gen,
        tmp_path_factory.mktemp("xcp_asan"),
        extra_flags=["-fsanitize=address,undefined", "-fno-sanitize-recover=all"],
    )


def _run_clean(exe: Path, lines: list[str]) -> list[str]:
    """Feed the harness `lines`; it must exit 0 with no sanitizer report. Its stdout lines."""
    res = subprocess.run(
        [str(exe), SECRET.hex()],
        input="\n".join([*lines, "Q"]) + "\n",
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr[-2000:]
    assert "runtime error" not in res.stderr and "Sanitizer" not in res.stderr
    return res.stdout.strip().splitlines()


def _unlock_lines(resource: int, seed_counter: int) -> list[str]:
    """GET_SEED/UNLOCK as harness lines: its seeds are bytes(counter + i), counter from 0."""
    seed = bytes((seed_counter + i) & 0xFF for i in range(32))
    key = hmac.new(SECRET, seed, hashlib.sha256).digest()
    return ["D " + frame(bytes([0xF8, 0, resource])).hex(),
            "D " + frame(bytes([0xF7, 32]) + key).hex()]


def test_sanitized_slave_is_clean_on_the_issue_9_sequence(asan_exe: Path) -> None:
    """The issue's exact sequence without and with the key (and the white-box oversized ODT)
    under ASan/UBSan: on the old code this is a global-buffer-overflow in send_odt."""
    h = Harness(asan_exe)  # only for the addresses
    active, counter = h.regions["active"][0], h.regions["counter"][0]
    h.close()
    packets = issue9_sequence(counter, active)
    lines = ["D " + frame(p).hex() for p in packets] + ["E 1000", "S"]
    # seed counter 1: xcp_initialize drew the pre-emption challenge first
    lines += _unlock_lines(RES_DAQ, 1) + ["D " + frame(p).hex() for p in packets[1:]]
    lines += ["E 2000", "E 3000", "P 0 20 248", "E 4000", "S"]
    out = _run_clean(asan_exe, lines)
    locked, unlocked = [ln for ln in out if ln.startswith("S ")]
    assert "dto_sent=0 " in locked and "protection=5" in locked
    assert "dto_sent=2 " in unlocked and "dto_dropped=1 " in unlocked


def test_sanitized_slave_survives_mutated_commands(asan_exe: Path) -> None:
    """AddressSanitizer + UBSan build of the harness, 20,000 near-miss datagrams, events and
    commits in between: no report, no crash, and still answering."""
    exe = asan_exe
    rng = random.Random(20261212)
    lines = ["D " + frame(b"\xff\x00").hex(), *_unlock_lines(RES_DAQ, 0)]
    for i, dgram in enumerate(_mutations(rng, 20000)):
        lines.append("D " + dgram.hex())
        if i % 50 == 0:
            lines += [f"E {i * 1000000}", "C", "D " + frame(b"\xff\x00").hex()]
    lines += ["D " + frame(b"\xff\x00").hex(), "D " + frame(b"\xfd").hex(), "S"]
    out = _run_clean(exe, lines)
    at = max(i for i, line in enumerate(out) if line.startswith("S "))  # Q: EV, session end
    stats = out[at]
    assert stats.startswith("S ") and "connected=1" in stats
    assert out[at - 2].startswith("R ff")  # GET_STATUS answered after all of it
    # unlocked: near-miss writes around the calibration shadow, committed as they come
    h = Harness(exe)
    try:
        h.connect()
        h.unlock()
        shadow, size = h.regions["shadow"]
        for _ in range(3000):
            addr = shadow + rng.randrange(-16, size + 16)
            data = bytes(rng.randrange(256) for _ in range(rng.choice([1, 4, 8, 8, 16, 24])))
            h.download(addr, data)
            h.commit()
        assert h.stats()["writes_accepted"] > 0
    finally:
        h.close()
    assert h.proc.returncode == 0


@pytest.mark.parametrize(
    "cc,flags",
    [
        ("cc", ["-Wconversion", "-Wshadow", "-Wstrict-prototypes"]),
        ("clang", ["-Wconversion", "-Wno-sign-conversion"]),
        ("aarch64-linux-gnu-gcc", []),
    ],
)
def test_slave_compiles_clean(cc: str, flags: list[str], tmp_path: Path) -> None:
    from sewt.codegen.a2l import POSIX_FLAGS, xcp_sources
    from sewt.codegen.build import PINNED_CFLAGS

    if shutil.which(cc) is None:
        pytest.skip(f"{cc} not installed")
    for src in xcp_sources():
        cmd = [cc, *PINNED_CFLAGS, *POSIX_FLAGS, *flags, "-c", str(src)]
        res = subprocess.run([*cmd, "-o", str(tmp_path / "o.o")], capture_output=True, text=True)
        assert res.returncode == 0, res.stderr
