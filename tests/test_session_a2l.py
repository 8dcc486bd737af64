"""The session A2L (`sewt load` → DIR/target.a2l) is the running target's: a plain pyxcp
master configured from that file alone connects, and GET_ID answers the EPK that the A2L
names and that lies at its ADDR_EPK (read back with SHORT_UPLOAD). pya2ldb reads the file.

Real processes on loopback, ephemeral ports; no supervising agent (a plain master)."""

from __future__ import annotations

import json
import logging
import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from sewt.host.cli import main
from sewt.host.target_lockstep import free_udp_port

_PYA2L_IDENT = """
import json, re, sys
import pya2l
from pya2l import model
s = pya2l.import_a2l(sys.argv[1], in_memory=True, progress_bar=False)
mp = s.query(model.ModPar).one()
raw = "\\n".join(str(i.raw) for i in s.query(model.IfData).all())
m = re.search(r"/begin XCP_ON_(UDP|TCP)_IP\\s+(\\S+)\\s+(\\d+)\\s+ADDRESS\\s+\\"([^\\"]+)\\"", raw)
event = re.search(r'/begin EVENT\\s+"[^"]*"\\s+"[^"]*"\\s+\\d+\\s+DAQ\\s+(\\S+)', raw)
open(sys.argv[2], "w").write(json.dumps({
    "addr_epk": [a.address for a in mp.addr_epk], "epk": mp.epk.identifier,
    "protocol": m.group(1), "port": int(m.group(3)), "host": m.group(4),
    "event_max_daq_list": int(event.group(1), 0),
    "measurements": {x.name: [x.longIdentifier, x.conversion]
                     for x in s.query(model.Measurement).all()},
    "units": {c.name: c.unit for c in s.query(model.CompuMethod).all()},
}))
"""


@pytest.fixture(scope="module")
def loaded(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Path, int]]:
    root = tmp_path_factory.mktemp("session_a2l")
    assert main(["build", "--build-dir", str(root)]) == 0
    port = free_udp_port()
    rc = main(["load", "--build-dir", str(root), "--xcp-port", str(port),
               "--cmd-port", str(free_udp_port()), "--can", f"udp:127.0.0.1:{free_udp_port()}",
               "--pwm", f"udp:127.0.0.1:{free_udp_port()}", "--no-rt", "--no-supervise",
               "--overrun-limit", "0", "--max-step-gap-ms", "1000", "--watchdog-ms", "1000"])
    assert rc == 0
    try:
        yield root, port
    finally:
        main(["load", "--stop", "--build-dir", str(root)])


def _pya2l(path: Path, out: Path) -> dict:
    res = subprocess.run([sys.executable, "-c", _PYA2L_IDENT, str(path), str(out)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr[-2000:]
    assert "[error]" not in res.stdout + res.stderr
    return dict(json.loads(out.read_text()))


def test_session_a2l_has_the_served_endpoint(loaded: tuple[Path, int],
                                             capsys: pytest.CaptureFixture[str]) -> None:
    root, port = loaded
    session = json.loads((root / "target.json").read_text())
    assert Path(session["a2l"]) == (root / "target.a2l").resolve()
    text = (root / "target.a2l").read_text()
    assert f'0x0100 {port} ADDRESS "127.0.0.1"' in text
    built = (root / "sewt-target.a2l").read_text()
    assert '0x0100 5555 ADDRESS "127.0.0.1"' in built  # the build's default, not the session's
    # nothing but the transport block differs
    strip = re.compile(r"/begin XCP_ON_UDP_IP.*?/end XCP_ON_UDP_IP", re.S)
    assert strip.sub("", text) == strip.sub("", built)


def test_a_pyxcp_master_from_the_session_a2l_alone_gets_the_epk(
        loaded: tuple[Path, int], tmp_path: Path) -> None:
    pytest.importorskip("pya2l")
    from pyxcp import Master
    from pyxcp.config import create_application_from_config

    root, _ = loaded
    a2l = _pya2l(root / "target.a2l", tmp_path / "ident.json")
    manifest = json.loads((root / "gen" / "manifest.json").read_text())
    assert a2l["epk"] == f"{manifest['definition_sha256']}/{manifest['params_sha256']}"
    assert a2l["event_max_daq_list"] == 8  # XCP_MAX_DAQ_LISTS of the slave
    # every runtime measurement: a description and a unit
    for name, (doc, conversion) in a2l["measurements"].items():
        assert doc, name
        assert a2l["units"][conversion], name
    assert a2l["units"][a2l["measurements"]["tm.tet_ns"][1]] == "ns"
    assert a2l["units"][a2l["measurements"]["xcp.dto_sent"][1]] == "count"
    (addr_epk,) = a2l["addr_epk"]
    app = create_application_from_config(
        {"Transport": {"Eth": {"host": a2l["host"], "port": a2l["port"],
                               "protocol": a2l["protocol"]}},
         "General": {"disable_error_handling": True}}, log_level=logging.WARNING)
    app.transport.timeout = 5.0
    with Master("eth", config=app) as xcp:
        xcp.connect()
        epk = xcp.identifier(5)  # GET_ID EPK: MTA at ADDR_EPK, then UPLOAD
        assert epk == a2l["epk"]
        at_addr = bytes(xcp.shortUpload(len(epk) + 1, addr_epk))
        assert at_addr == a2l["epk"].encode() + b"\0"
        assert xcp.identifier(0) == a2l["epk"]  # ASCII text: the EPK in the response
        assert xcp.identifier(1) == "target"  # the ASAM MC2 file name: target.a2l
        xcp.disconnect()


def test_every_runtime_member_is_described_by_name(loaded: tuple[Path, int]) -> None:
    """codegen/a2l_docs.py lists each tm.* and xcp.* member of the built target: a member
    added to the C structs without a unit and description of its own is caught here."""
    from sewt.codegen.a2l_docs import RUNTIME_DOCS
    from sewt.host.xcp_client import A2l

    root, _ = loaded
    a2l = A2l.load(root / "target.a2l")
    runtime = {n for n in a2l.signals if n.startswith(("tm.", "xcp."))}
    assert runtime and runtime <= set(RUNTIME_DOCS), sorted(runtime - set(RUNTIME_DOCS))
    assert a2l["tm.tet_ns"].unit == "ns" and a2l["tm.overruns"].unit == "count"
    assert a2l["host_cmd.arm_count"].unit == "count"


def test_the_session_transport_block_follows_the_session() -> None:
    """A TCP session (target.json says so) gets XCP_ON_TCP_IP; only that block changes."""
    from sewt.codegen.a2l import XcpEndpoint, with_endpoint
    from sewt.errors import UserError
    from sewt.host.commands.load import _session_protocol
    from sewt.host.link import Session

    built = ('    /begin IF_DATA XCP\n      /begin XCP_ON_UDP_IP\n'
             '        0x0100 5555 ADDRESS "127.0.0.1"\n      /end XCP_ON_UDP_IP\n'
             '    /end IF_DATA\n')
    tcp = with_endpoint(built, XcpEndpoint(host="10.0.0.7", port=6001, protocol="TCP"))
    assert tcp == built.replace("UDP", "TCP").replace("5555", "6001").replace(
        "127.0.0.1", "10.0.0.7")
    assert with_endpoint(tcp, XcpEndpoint()) == built  # and back
    with pytest.raises(UserError, match="exactly one XCP_ON_UDP_IP/XCP_ON_TCP_IP block"):
        with_endpoint("/begin IF_DATA XCP\n/end IF_DATA\n", XcpEndpoint())
    session = Session("127.0.0.1", 5555, 0, "a.a2l", "k", "exe", "0" * 64)
    assert _session_protocol(session) == "UDP"
    session.xcp_protocol = "tcp"  # type: ignore[attr-defined]  # what a TCP load records
    assert _session_protocol(session) == "TCP"
