"""The station without a target: the vendored uPlot as pinned, the page self-contained (no
CDN), the token rule of every control action and the loopback Host check (aiohttp's test
client against a stand-in operator), `sewt station --help`."""

from __future__ import annotations

import asyncio
import re
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("aiohttp")

from aiohttp.test_utils import TestClient, TestServer

from sewt.errors import UserError
from sewt.host.cli import main
from sewt.host.station import vendor
from sewt.host.station.server import STATIC, Station


def test_vendored_uplot_is_the_pinned_file_with_its_licence() -> None:
    assert vendor.check() == []
    js = STATIC / "uPlot.iife.min.js"
    assert vendor.sha256(js) == vendor.FILES["package/dist/uPlot.iife.min.js"][1]
    assert "MIT License" in (STATIC / "uPlot.LICENSE").read_text()


def test_the_page_loads_nothing_from_outside() -> None:
    html = (STATIC / "index.html").read_text()
    refs = re.findall(r'(?:src|href)="([^"]+)"', html)
    assert refs and all(r.startswith("/static/") for r in refs), refs
    assert "__SEWT_TOKEN__" in html


def test_station_help(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["station", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "--port" in out and "--bind ADDRESS" in out and "--session FILE" in out


class _Op:
    """The actions the server may call, recorded instead of sent."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, Any]] = []
        self.fired = 0

    def fire_disarm(self) -> None:
        self.fired += 1

    def disarm(self) -> str:
        self.calls.append(("disarm", None))
        return "disarm sent"

    def arm(self) -> str:
        self.calls.append(("arm", None))
        return "arm: DISARMED -> ARMED"

    def switch(self, which: str, on: bool) -> str:
        self.calls.append((which, on))
        return f"{which} {on}"

    def stick(self, rad_s: float) -> str:
        self.calls.append(("stick", rad_s))
        return "stick"

    def set_param(self, name: str, value: float) -> str:
        self.calls.append((name, value))
        return name

    ack = reset = arm


def _station(embed: bool) -> tuple[Station, _Op]:
    op = _Op()
    return Station(op, None, "s3cret", embed_token=embed), op  # type: ignore[arg-type]


async def _requests(station: Station, requests: list[tuple[str, str, dict[str, str]]]
                    ) -> list[tuple[int, str]]:
    out = []
    async with TestClient(TestServer(station.app())) as client:
        for method, path, headers in requests:
            res = await client.request(method, path, json={"on": True, "rad_s": 0.1},
                                       headers=headers)
            out.append((res.status, await res.text()))
    return out


def test_control_needs_the_token_and_nothing_is_called_without() -> None:
    station, op = _station(embed=False)
    reqs = [("POST", f"/api/action/{a}", h) for a in ("arm", "ctrl", "stick", "ack")
            for h in ({}, {"X-Sewt-Token": "wrong"}, {"X-Sewt-Token": ""})]
    got = asyncio.run(_requests(station, reqs))
    assert [s for s, _ in got] == [403] * len(reqs)
    assert op.calls == []
    got = asyncio.run(_requests(station, [("POST", "/api/action/arm",
                                           {"X-Sewt-Token": "s3cret"})]))
    assert got[0][0] == 200 and op.calls == [("arm", None)]


def test_disarm_is_taken_from_anyone() -> None:
    station, op = _station(embed=False)
    got = asyncio.run(_requests(station, [("POST", "/api/action/disarm", {})]))
    assert got[0][0] == 200 and op.fired == 1 and op.calls == [("disarm", None)]


def test_the_token_is_in_the_page_on_loopback_only() -> None:
    bound, _ = _station(embed=False)
    local, _ = _station(embed=True)
    (_, page_bound), = asyncio.run(_requests(bound, [("GET", "/", {})]))
    (_, page_local), = asyncio.run(_requests(local, [("GET", "/", {})]))
    assert "s3cret" not in page_bound and 'SEWT_TOKEN = ""' in page_bound
    assert 'SEWT_TOKEN = "s3cret"' in page_local


def test_loopback_station_refuses_other_host_names() -> None:
    """A DNS-rebinding page (evil.example resolving to 127.0.0.1) must not read the page."""
    station, _ = _station(embed=True)
    got = asyncio.run(_requests(station, [("GET", "/", {"Host": "evil.example:8080"}),
                                          ("GET", "/", {"Host": "127.0.0.1:8080"}),
                                          ("GET", "/", {"Host": "localhost:8080"})]))
    assert [s for s, _ in got] == [403, 200, 200]


class _Session:
    """A supervising session that records the writes (no target)."""

    def __init__(self) -> None:
        from sewt.host.xcp_client import A2l, Signal

        self.a2l = A2l()
        self.a2l.signals["cmd_stick_roll_rate_rad_s"] = Signal(
            "cmd_stick_roll_rate_rad_s", "CHARACTERISTIC", 0, "FLOAT64_IEEE", "rad/s",
            -0.2617993877991494, 0.2617993877991494)
        self.writes: list[tuple[str, float]] = []

    def write(self, name: str, value: float, checked: bool = True) -> None:
        self.writes.append((name, value))


def test_a_late_older_stick_request_is_dropped() -> None:
    """HTTP requests overtake each other: the release (0) must not be undone by a refresh
    of the deflected stick that arrives after it."""
    from sewt.host.link import Session
    from sewt.host.station.control import Operator

    session = _Session()
    target = Session("127.0.0.1", 1, 1, "", "", "", "")
    op = Operator(target, session, None)  # type: ignore[arg-type]
    op.stick(0.1, "page", 1)
    op.stick(0.0, "page", 3)  # the release
    assert op.stick(0.1, "page", 2).endswith("dropped")  # the refresh sent before it
    assert session.writes == [("cmd_stick_roll_rate_rad_s", 0.1),
                              ("cmd_stick_roll_rate_rad_s", 0.0)]
    assert op.stick_sent == 0.0
    with pytest.raises(Exception, match="outside"):
        op.stick(1.0, "page", 4)  # bounds checked in the station too


class _FlakyDaq:
    """A DAQ source (what the station's client gives `record`) with 500 samples waiting,
    whose link fails at the third keep-alive."""

    def __init__(self) -> None:
        from sewt.host.xcp_client import A2l, Signal

        self.a2l = A2l(signals={
            "tm.step_counter": Signal("tm.step_counter", "MEASUREMENT", 0, "ULONG", "", 0.0,
                                      4e9),
            "phi_rad": Signal("phi_rad", "MEASUREMENT", 8, "FLOAT64_IEEE", "rad", -4.0, 4.0)})
        self.keepalives = 0

    def start_daq(self, names: list[str]) -> object:
        from types import SimpleNamespace

        from sewt.host.xcp_client import DaqStream

        rows = [[float(k), 1e-3 * k] if names[0] == "tm.step_counter" else [1e-3 * k, float(k)]
                for k in range(1, 501)]
        return DaqStream(list(names), SimpleNamespace(rows=rows,
                                                      timestamps=list(range(1000, 501000, 1000))))

    def stop_daq(self, stream: object) -> None:
        del stream

    def status(self) -> None:
        self.keepalives += 1
        if self.keepalives >= 3:
            raise OSError("link lost")


def test_a_station_recording_cut_by_a_link_error_keeps_its_samples(tmp_path: Path) -> None:
    """The page's recording whose link fails: the samples taken are in the file (stopped
    early) and the page's error says where (issue 14: a recording never loses its data)."""
    from types import SimpleNamespace

    from sewt.host.recording import read_mf4
    from sewt.host.station.jobs import Jobs

    op = SimpleNamespace(client=_FlakyDaq(), target=SimpleNamespace(host="127.0.0.1",
                                                                     xcp_port=5555))
    jobs = Jobs(tmp_path, op)  # type: ignore[arg-type]
    assert jobs.record_start("run1") == f"recording to {tmp_path / 'recordings' / 'run1.mf4'}"
    assert jobs._thread is not None
    jobs._thread.join(timeout=30.0)
    path = tmp_path / "recordings" / "run1.mf4"
    assert jobs.result == {"error": f"link lost; the 500 samples taken are in {path}"}
    rec = read_mf4(path)
    assert rec.samples == 500 and list(rec.data["tm.step_counter"][:3]) == [1.0, 2.0, 3.0]
    assert rec.meta["stopped_early"] == "1" and rec.meta["name"] == "run1"


class _Target(_FlakyDaq):
    """_FlakyDaq with the operator commands of a target that arms when asked (the link
    never fails here: the vwt does)."""

    def __init__(self) -> None:
        from sewt.host.xcp_client import Signal

        super().__init__()
        for name in ("cmd_stick_roll_rate_rad_s", "cmd_ctrl_enable", "cmd_gla_enable",
                     "cmd_arm_count", "cmd_disarm_count"):
            self.a2l.signals[name] = Signal(name, "CHARACTERISTIC", 64, "FLOAT64_IEEE", "",
                                            -1e9, 1e9)
        self.values: dict[str, float] = {"tm.state": 1.0, "cmd_arm_count": 0.0,
                                         "cmd_disarm_count": 0.0}

    def read(self, name: str) -> float:
        return self.values.get(name, 0.0)

    def write(self, name: str, value: float) -> None:
        self.values[name] = value
        if name == "cmd_arm_count":
            self.values["tm.state"] = 2.0  # ARMED
        if name == "cmd_disarm_count":
            self.values["tm.state"] = 1.0  # DISARMED

    def status(self) -> None:
        pass


@pytest.mark.parametrize("number", [3, 4])
def test_a_station_scenario_whose_vwt_goes_away_disarms_and_keeps_its_samples(
        number: int, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import socket
    import threading
    from types import SimpleNamespace

    from sewt.host.recording import read_mf4
    from sewt.host.sil import scenarios
    from sewt.host.station import jobs as station_jobs

    monkeypatch.setattr(station_jobs, "_SilRun", lambda root, number: None)  # no SIL here
    vwt = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    vwt.bind(("127.0.0.1", 0))
    answered = threading.Event()
    heard: list[str] = []
    setup = 5 if number == 4 else 4  # gust off, hz, amp 0, (4: the sensor bias), gust on

    def tunnel() -> None:  # the set-up is answered: then it goes away
        for _ in range(setup):
            data, peer = vwt.recvfrom(256)
            heard.append(data.decode())
            vwt.sendto(b"ok", peer)
        answered.set()

    threading.Thread(target=tunnel, daemon=True).start()
    target = _Target()
    op = SimpleNamespace(client=target, target=SimpleNamespace(host="127.0.0.1", xcp_port=1))
    jobs = station_jobs.Jobs(tmp_path, op, vwt=f"127.0.0.1:{vwt.getsockname()[1]}")  # type: ignore[arg-type]
    try:
        jobs.scenario(number)
        assert jobs._thread is not None
        jobs._thread.join(timeout=60.0)
    finally:
        vwt.close()
    assert answered.is_set()
    if number == 4:  # the sensors biased as `sewt sil 4`, in exact hex floats
        bias = scenarios.get(4, 0.5).sensor_bias
        assert heard[3] == "bias " + ",".join(float(b).hex() for b in bias)
    assert heard[-1] == "gust on"
    path = tmp_path / f"scenario{number}.mf4"
    error = jobs.result["error"]
    assert error.startswith("virtual wind tunnel at 127.0.0.1:") and error.endswith(
        f"; the 500 samples taken are in {path}"), error
    assert target.values["cmd_disarm_count"] == 1.0 and target.values["tm.state"] == 1.0
    rec = read_mf4(path)
    assert rec.samples == 500 and rec.meta["stopped_early"] == "1"
    assert rec.meta["scenario"] == str(number)


def test_the_station_runs_the_four_paper_scenarios_and_no_other(tmp_path: Path) -> None:
    from types import SimpleNamespace

    from sewt.host.station.jobs import Jobs

    op = SimpleNamespace(client=None, target=SimpleNamespace(host="127.0.0.1", xcp_port=1))
    with pytest.raises(UserError, match=r"scenario 5: 1, 2, 3 or 4"):
        Jobs(tmp_path, op).scenario(5)  # type: ignore[arg-type]
    buttons = {n for html in STATIC.glob("*.html")
               for n in re.findall(r'class="scn" data-n="(\d)"', html.read_text())}
    assert buttons == {"1", "2", "3", "4"}
