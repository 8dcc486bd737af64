"""`sewt status` reads its 18 signals in one request to the agent, and the agent in a few
SHORT_UPLOADs (issue 14: a one-shot verb against a running target within 0.5 s; it made 20
agent connections and 18 uploads). Counted, never timed.

Real processes on loopback: the default build, `sewt load --no-supervise`, and the agent
(`AgentServer` with a `SupervisingSession`, what `sewt supervise` runs) in this process so
that its requests and uploads can be counted."""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from sewt.host.cli import main
from sewt.host.commands.operate import STATUS_SIGNALS
from sewt.host.link import Session, connect, key_of
from sewt.host.supervising import AGENT_SOCKET, AgentServer, SupervisingSession, running
from sewt.host.target_lockstep import free_udp_port
from sewt.host.xcp_client import Signal, XcpClient, XcpTargetError, upload_spans

NAMES = ["tm.state", *STATUS_SIGNALS]
# the values that cannot change while the target idles disarmed
STEADY = ["tm.state", "tm.faults", "tm.last_faults", "tm.host_link_lost", "tm.arm_rejects",
          "tm.params_match", "phi_rad", "p_rad_s", "ctrl_enable", "gla_enable",
          "stick_roll_rate_rad_s"]
KEYS = ["state", "faults", "last_faults", "step", "tet_us", "tet_max_us", "overruns", "skipped",
        "daq_fresh", "daq_age_steps", "host_link_lost", "arm_rejects", "params_match", "ctrl",
        "gla", "stick_deg_s", "phi_deg", "p_deg_s", "locked"]


def _sig(name: str, address: int, datatype: str = "ULONG") -> Signal:
    return Signal(name, "MEASUREMENT", address, datatype, "", 0.0, 1.0)


def test_neighbours_share_an_upload_within_the_gap_and_the_packet() -> None:
    a, b, c = _sig("a", 100), _sig("b", 104), _sig("c", 124)  # b touches a; c 16 bytes on
    d = _sig("d", 145, "FLOAT64_IEEE")  # 17 bytes after c's end: a span of its own
    spans = upload_spans([d, c, b, a, a], max_bytes=251)
    assert [(s, n, [m.name for m in ms]) for s, n, ms in spans] == [
        (100, 28, ["a", "a", "b", "c"]), (145, 8, ["d"])]
    # a span never exceeds what one SHORT_UPLOAD carries
    spans = upload_spans([a, b, c], max_bytes=8)
    assert [(s, n) for s, n, _ in spans] == [(100, 8), (124, 4)]
    assert upload_spans([], 251) == []


@pytest.fixture(scope="module")
def loaded(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    root = tmp_path_factory.mktemp("status_reads")
    assert main(["build", "--build-dir", str(root)]) == 0
    rc = main(["load", "--build-dir", str(root), "--xcp-port", str(free_udp_port()),
               "--cmd-port", str(free_udp_port()), "--can", f"udp:127.0.0.1:{free_udp_port()}",
               "--pwm", f"udp:127.0.0.1:{free_udp_port()}", "--no-rt", "--no-supervise",
               "--overrun-limit", "0", "--max-step-gap-ms", "1000", "--watchdog-ms", "1000"])
    assert rc == 0
    try:
        yield root
    finally:
        main(["load", "--stop", "--build-dir", str(root)])


class CountingAgent(AgentServer):
    """The agent of `sewt supervise`, counting the requests it answers."""

    def __init__(self, path: Path, session: SupervisingSession) -> None:
        super().__init__(path, session)
        self.ops: list[str] = []

    def answer(self, req: dict[str, Any]) -> dict[str, Any]:
        self.ops.append(str(req.get("op")))
        return super().answer(req)


def _count_uploads(client: XcpClient, monkeypatch: pytest.MonkeyPatch) -> list[int]:
    sizes: list[int] = []
    raw = client.read_raw

    def counted(address: int, size: int) -> bytes:
        sizes.append(size)
        return raw(address, size)

    monkeypatch.setattr(client, "read_raw", counted)
    return sizes


def test_status_is_one_agent_request_and_a_few_uploads(
        loaded: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    session = Session.load(loaded)
    sup = SupervisingSession(session.a2l_model(), key_of(session))
    sup.open()
    path = loaded / AGENT_SOCKET
    with running(CountingAgent(path, sup)) as agent:
        session.agent_socket = str(path)
        session.save(loaded)
        try:
            sizes = _count_uploads(sup.client, monkeypatch)
            assert main(["status", "--build-dir", str(loaded)]) == 0
            out, err = capsys.readouterr()
            ops, uploads = list(agent.ops), list(sizes)
            sizes.clear()
            with connect(session) as via:  # through the agent, name by name
                one_by_one = {n: via.read(n) for n in NAMES}
            per_name = list(sizes)
        finally:
            session.agent_socket = ""
            session.save(loaded)
    assert err == ""
    assert re.findall(r"(\w+)=", out) == KEYS and out.count("\n") == 1
    assert "state=DISARMED" in out and "params_match=1" in out
    assert ops == ["ping", "read_many", "locked"]  # on one connection (AgentClient)
    spans = upload_spans([session.a2l_model()[n] for n in NAMES], 251)
    assert len(uploads) == len(spans) < len(NAMES) // 4
    assert per_name == [session.a2l_model()[n].size for n in NAMES]  # `read`: one upload per name
    line = dict(w.split("=", 1) for w in out.split())
    assert int(line["step"]) <= one_by_one["tm.step_counter"]
    assert line["phi_deg"] == f"{one_by_one['phi_rad']:.2f}"


def test_read_many_gives_what_read_gives_also_where_a_span_is_refused(
        loaded: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    session = Session.load(loaded)
    with connect(session, unlock=True, supervise=False) as xcp:
        sizes = _count_uploads(xcp, monkeypatch)
        together = xcp.read_many(NAMES)
        assert list(together) == NAMES
        assert len(sizes) < len(NAMES)
        one_by_one = {n: xcp.read(n) for n in NAMES}
        assert {n: together[n] for n in STEADY} == {n: one_by_one[n] for n in STEADY}
        assert together["tm.step_counter"] <= one_by_one["tm.step_counter"]

        # a target that refuses a span (its gap is in no area it serves): name by name
        single = {(sig.address, sig.size) for sig in xcp.a2l.signals.values()}
        raw = xcp.read_raw

        def refusing(address: int, size: int) -> bytes:
            if (address, size) not in single:
                raise XcpTargetError(0x22, "ERR_ACCESS_DENIED", "SHORT_UPLOAD")
            return raw(address, size)

        monkeypatch.setattr(xcp, "read_raw", refusing)
        again = xcp.read_many(NAMES)
        assert {n: again[n] for n in STEADY} == {n: one_by_one[n] for n in STEADY}
        monkeypatch.setattr(xcp, "read_raw", lambda *_: refusing(1, 3))
        with pytest.raises(XcpTargetError):  # a refused single signal is the error it was
            xcp.read_many(["tm.state"])
