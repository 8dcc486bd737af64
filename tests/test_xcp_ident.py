"""GET_ID and the calibration page commands of the slave (target_c/xcp/xcp_ident.c), in
lockstep through tests/c/xcp_harness.c; and the A2L advertising exactly that."""

from __future__ import annotations

import re
import struct
from collections.abc import Iterator
from pathlib import Path

import pytest
import test_xcp_unit as unit
from test_xcp_unit import ERR_ACCESS_LOCKED, ERR_MODE_NOT_VALID, Harness, err

from sewt.codegen.a2l import MAX_DAQ_LISTS
from sewt.paths import TARGET_C

ERR_PAGE_NOT_VALID, ERR_SEGMENT_NOT_VALID = 0x26, 0x28
EPK = b"harness-epk/0123456789abcdef"
GET_ID, UPLOAD = 0xFA, 0xF5
GET_CAL_PAGE, SET_CAL_PAGE = 0xEA, 0xEB


built = unit.built  # the harness executable, built once per module


@pytest.fixture
def h(built: tuple[Path, list[dict]]) -> Iterator[Harness]:
    harness = Harness(built[0])
    yield harness
    harness.close()


def get_id(h: Harness, kind: int) -> tuple[int, int, bytes]:
    res = h.xcp(bytes([GET_ID, kind]))
    assert res is not None and res[0] == 0xFF, res
    mode, length = res[1], struct.unpack("<I", res[4:8])[0]
    return mode, length, res[8:]


def test_get_id_epk_is_uploaded_from_its_address(h: Harness) -> None:
    h.connect()
    mode, length, inline = get_id(h, 5)
    assert (mode & 1, length, inline) == (0, len(EPK), b"")  # by UPLOAD from the MTA
    res = h.xcp(bytes([UPLOAD, length]))
    assert res == b"\xff" + EPK
    addr, size = h.regions["epk"]
    assert size == len(EPK) + 1  # NUL included: the A2L generator checks the bytes
    assert h.upload(addr, size) == b"\xff" + EPK + b"\0"  # readable without unlock


def test_get_id_text_and_name_are_in_the_response(h: Harness) -> None:
    h.connect()
    assert get_id(h, 0) == (1, len(EPK), EPK)
    assert get_id(h, 1) == (1, 7, b"harness")
    assert get_id(h, 3) == (1, 0, b"")  # not available: length 0
    assert h.xcp(bytes([GET_ID])) == err(0x21)  # too short: CMD_SYNTAX


def test_cal_page_commands_are_locked_until_seed_and_key(h: Harness) -> None:
    h.connect()
    assert h.xcp(bytes([GET_CAL_PAGE, 0x01, 0])) == err(ERR_ACCESS_LOCKED)
    assert h.xcp(bytes([SET_CAL_PAGE, 0x03, 0, 0])) == err(ERR_ACCESS_LOCKED)
    assert h.unlock() == bytes([0xFF, 0x04])  # DAQ still locked, CAL/PAG open
    assert h.xcp(bytes([GET_CAL_PAGE, 0x01, 0])) == bytes([0xFF, 0, 0, 0])
    assert h.xcp(bytes([GET_CAL_PAGE, 0x02, 0])) == bytes([0xFF, 0, 0, 0])
    assert h.xcp(bytes([GET_CAL_PAGE, 0x03, 0])) == err(ERR_MODE_NOT_VALID)
    assert h.xcp(bytes([GET_CAL_PAGE, 0x01, 1])) == err(ERR_SEGMENT_NOT_VALID)


def test_set_cal_page_accepts_only_page_0(h: Harness) -> None:
    h.connect()
    h.unlock()
    assert h.xcp(bytes([SET_CAL_PAGE, 0x03, 0, 0])) == b"\xff"
    assert h.xcp(bytes([SET_CAL_PAGE, 0x83, 7, 0])) == b"\xff"  # ALL: segment ignored
    assert h.xcp(bytes([SET_CAL_PAGE, 0x01, 0, 1])) == err(ERR_PAGE_NOT_VALID)
    assert h.xcp(bytes([SET_CAL_PAGE, 0x02, 1, 0])) == err(ERR_SEGMENT_NOT_VALID)
    assert h.xcp(bytes([SET_CAL_PAGE, 0x80, 0, 0])) == err(ERR_MODE_NOT_VALID)
    assert h.xcp(bytes([SET_CAL_PAGE, 0x04, 0, 0])) == err(ERR_MODE_NOT_VALID)


def test_a2l_daq_list_count_is_the_slaves() -> None:
    header = (TARGET_C / "xcp" / "xcp_slave.h").read_text()
    m = re.search(r"#define XCP_MAX_DAQ_LISTS (\d+)u", header)
    assert m is not None and int(m.group(1)) == MAX_DAQ_LISTS


def test_a2l_advertises_the_commands_the_slave_dispatches() -> None:
    """Every OPTIONAL_CMD of the A2L has a handler: its code is in the slave's min_length."""
    template = (Path(__file__).parents[1] / "templates" / "a2l.j2").read_text()
    advertised = set(re.findall(r"OPTIONAL_CMD (\w+)", template))
    protocol = (TARGET_C / "xcp" / "xcp_protocol.h").read_text()
    slave = (TARGET_C / "xcp" / "xcp_slave.c").read_text()
    lengths = slave[slave.index("static size_t min_length"):slave.index("static void dispatch")]
    served = set(re.findall(r"case XCP_CMD_(\w+):", lengths))
    assert advertised <= served, advertised - served
    assert {"GET_ID", "GET_CAL_PAGE", "SET_CAL_PAGE"} <= advertised
    for name in advertised:
        assert f"#define XCP_CMD_{name} " in protocol


def test_the_a2l_refuses_an_image_whose_epk_is_not_the_manifests(tmp_path: Path) -> None:
    """ADDR_EPK only for the bytes the manifest says: a stale executable is an error."""
    import subprocess

    from sewt.codegen.a2l import Image, SymbolMap, epk_address, epk_of
    from sewt.errors import UserError

    manifest = {"definition_sha256": "ab" * 32, "params_sha256": "cd" * 32}
    src = tmp_path / "epk.c"
    exe = tmp_path / "epk"
    symbols = SymbolMap("x", "x", "x", "x", epk="the_epk")
    for text, ok in ((epk_of(manifest), True), ("ab" * 32 + "/" + "ce" * 32, False)):
        src.write_text(f'const char the_epk[] = "{text}";\n'
                       'int main(void) { return the_epk[0]; }\n')
        subprocess.run(["cc", "-fno-pie", "-no-pie", str(src), "-o", str(exe)], check=True)
        image = Image(exe)
        if ok:
            addr = epk_address(manifest, image, symbols)
            assert addr == image.symbols["the_epk"][0]
        else:
            with pytest.raises(UserError, match="the manifest's EPK is"):
                epk_address(manifest, image, symbols)
