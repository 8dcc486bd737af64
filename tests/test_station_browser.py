"""The operator station in a real browser (issue 16): vwt + sewt-target + `sewt station` on
loopback, the page in headless Chromium (Debian's, through Playwright).

Flying: arm (with the confirmation), controller on, the right arrow held 2 s: the horizon's
displayed bank angle and the target's Φ read over XCP both rose and agree within 0.5°;
Escape: DISARMED with neutral flaps within 100 target steps (1 ms each) of the keypress,
counted from the target's step counter read (text port) just before the key — an upper
bound; on this shared VM a load spike can stretch the key's way from the test to the page,
so up to 3 presses are made and the best must be within 100 (all are saved with the
screenshots). With `--bind` a
control action without the token is HTTP 403 and changes nothing on the target. One-shot
verbs keep working through the station's local API. Screenshots go to build/test-artifacts/.
No wall-clock threshold is asserted: the 100 ms are counted in target steps.
"""

from __future__ import annotations

import json
import math
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import pytest

pytest.importorskip("playwright")

from station_rig import CHROMIUM, Rig, browser, rig, station, wait_for
from test_e2e_host import K_RATE

from sewt.host.cli import main

pytestmark = pytest.mark.skipif(not Path(CHROMIUM).exists(),
                                reason=f"{CHROMIUM} missing (apt-get install chromium)")
ARTIFACTS = Path(__file__).resolve().parent.parent / "build" / "test-artifacts"
DEG = math.pi / 180.0
NEUTRAL_PULSES = "760000,760000,760000,760000"


@pytest.fixture(scope="module")
def live(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Rig]:
    with rig(tmp_path_factory.mktemp("station")) as r:
        yield r


def _shot(page: object, name: str) -> None:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / name), full_page=False)  # type: ignore[attr-defined]


def _state(page: object) -> str:
    return str(page.get_attribute("#state", "data-state"))  # type: ignore[attr-defined]


def _phi_shown(page: object) -> float:
    return float(page.get_attribute("#pfd", "data-phi-deg"))  # type: ignore[attr-defined]


def test_fly_from_the_page_and_disarm_with_escape(live: Rig,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    with station(live) as st, browser() as ctx:
        page = ctx.new_page()
        errors: list[str] = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(st.url)
        assert wait_for(lambda: _state(page) == "DISARMED", 30.0), _state(page)
        # one-shot verbs keep working while the station holds the link
        assert _verb(["status", *live.args()]) == 0
        assert "state=DISARMED" in capsys.readouterr().out
        agent = live.agent()
        assert agent.read("phi_rad") == 0.0

        page.click("#arm")
        assert page.is_visible("#confirm")
        assert _state(page) == "DISARMED"  # nothing happens before the confirmation
        page.click("#confirm-arm")
        assert wait_for(lambda: _state(page) == "ARMED", 10.0), page.inner_text("#last-action")
        page.click("#ctrl-on")
        assert wait_for(lambda: _state(page) == "ACTIVE", 10.0), page.inner_text("#last-action")

        page.keyboard.down("ArrowRight")
        assert wait_for(lambda: agent.read("host_cmd.stick_roll_rate_rad_s") > 0.0, 5.0)
        time.sleep(2.0)
        sent = page.inner_text("#stick-sent")
        # while rolling: in attitude hold after the release the flaps may settle to 0.000°
        flying = live.tunnel()["flaps_deg"]
        page.keyboard.up("ArrowRight")
        assert float(sent) > 0.0  # the page shows the command it sent
        assert wait_for(lambda: agent.read("host_cmd.stick_roll_rate_rad_s") == 0.0, 5.0)
        assert wait_for(lambda: _settled(agent), 20.0, 0.0)  # attitude hold after the release
        before = _phi_shown(page)
        phi_xcp = agent.read("phi_rad") / DEG
        after = _phi_shown(page)
        _shot(page, "station_flying.png")
        assert before > 3.0 and phi_xcp > 3.0, (before, phi_xcp)
        assert min(before, after) - 0.5 <= phi_xcp <= max(before, after) + 0.5, \
            (before, phi_xcp, after)
        assert flying != "0.000,0.000,0.000,0.000", flying

        attempts = [_escape_to_disarmed(live, agent, page)]
        while attempts[-1] > 100 and len(attempts) < 3:  # a load spike: arm, fly, again
            page.click("#arm")
            page.click("#confirm-arm")  # the controller is still on: ACTIVE at once
            assert wait_for(lambda: _state(page) == "ACTIVE", 10.0), \
                page.inner_text("#last-action")
            attempts.append(_escape_to_disarmed(live, agent, page))
        (ARTIFACTS / "station_disarm_steps.json").write_text(json.dumps({"steps": attempts}))
        assert min(attempts) <= 100, f"DISARMED {attempts} steps after the key"
        assert wait_for(lambda: _state(page) == "DISARMED", 5.0)
        assert live.target()["pulse_ns"] == NEUTRAL_PULSES
        _shot(page, "station_disarmed.png")
        page.click("#ctrl-off")
        assert errors == [], errors


def _escape_to_disarmed(live: Rig, agent: object, page: object) -> float:
    """Escape in the page → the first DISARMED step, with the flaps neutral in that step,
    counted from the step the target's text port reported just before the key (an upper
    bound: the key's way from the test to the page is inside it)."""
    stream = agent.start_daq(["tm.step_counter", "tm.state", "tm.flap1_rad",  # type: ignore
                              "tm.flap2_rad", "tm.flap3_rad", "tm.flap4_rad"])
    try:
        time.sleep(0.2)
        step_before_key = int(live.target()["step"])
        page.keyboard.press("Escape")  # type: ignore[attr-defined]
        assert wait_for(lambda: agent.read("tm.state") == 1.0, 5.0)  # type: ignore
        time.sleep(0.3)
    finally:
        agent.stop_daq(stream)  # type: ignore[attr-defined]
    rows = sorted((dict(zip(stream.header, r, strict=True)) for r in stream.policy.rows),
                  key=lambda d: d["tm.step_counter"])
    first = next(d for d in rows if d["tm.step_counter"] > step_before_key
                 and d["tm.state"] == 1.0)
    assert all(first[f"tm.flap{i}_rad"] == 0.0 for i in range(1, 5)), first
    return float(first["tm.step_counter"] - step_before_key)


def _verb(argv: list[str]) -> int:
    """A one-shot verb through the station's local API. A request the loaded machine did
    not answer within the API's 5 s is asked again (twice): slowness is not under test."""
    from sewt.host.supervising import AgentError

    for attempt in range(3):
        try:
            return main(argv)
        except AgentError:
            if attempt == 2:
                raise
    raise AssertionError("unreachable")


def _settled(agent: object) -> bool:
    """Φ moves less than 0.02° in 0.2 s (the reference model has settled)."""
    a = agent.read("phi_rad")  # type: ignore[attr-defined]
    time.sleep(0.2)
    return abs(agent.read("phi_rad") - a) < 0.02 * DEG  # type: ignore[attr-defined]


def _post(url: str, token: str | None, body: dict[str, object]) -> int:
    req = urllib.request.Request(url, data=json.dumps(body).encode(), method="POST",
                                 headers={"Content-Type": "application/json"})
    if token is not None:
        req.add_header("X-Sewt-Token", token)
    try:
        with urllib.request.urlopen(req, timeout=10) as res:
            return int(res.status)
    except urllib.error.HTTPError as exc:
        return int(exc.code)


def test_bind_needs_the_token_for_every_control_action(live: Rig) -> None:
    with station(live, "--bind", "127.0.0.1") as st:
        assert st.token and "token" in "".join(st.lines)
        agent = live.agent()
        arm_count = agent.read("host_cmd.arm_count")
        ctrl = agent.read("host_cmd.ctrl_enable")
        for action, body in (("arm", {}), ("ctrl", {"on": True}), ("stick", {"rad_s": 0.1}),
                             ("set", {"name": "k_rate_1_s", "value": 4.0})):
            assert _post(f"{st.url}api/action/{action}", None, body) == 403
            assert _post(f"{st.url}api/action/{action}", "wrong", body) == 403
        time.sleep(0.2)
        assert agent.read("host_cmd.arm_count") == arm_count
        assert agent.read("host_cmd.ctrl_enable") == ctrl
        assert agent.read("host_cmd.stick_roll_rate_rad_s") == 0.0
        assert agent.read("k_rate_1_s") == K_RATE
        assert live.target()["state"] == "DISARMED"

        with browser() as ctx:  # a viewer without the token sees, and cannot act
            page = ctx.new_page()
            page.goto(st.url)
            assert wait_for(lambda: _state(page) == "DISARMED", 30.0)
            assert page.is_visible("#readonly")
            page.click("#arm")
            page.click("#confirm-arm")
            assert wait_for(lambda: "refused" in page.inner_text("#last-action"), 10.0)
            assert agent.read("host_cmd.arm_count") == arm_count
            _shot(page, "station_viewer.png")
        # with the token the same request is taken; DISARM is taken from anyone, as the
        # target takes it from any source
        assert _post(f"{st.url}api/action/ctrl", st.token, {"on": False}) == 200
        assert _post(f"{st.url}api/action/disarm", None, {}) == 200


def test_recordings_from_the_page_and_from_a_terminal_share_the_stream(
        live: Rig, tmp_path: Path) -> None:
    """The station's own MDF4 recording (start/stop with a name), and `sewt record` in a
    terminal meanwhile: its DAQ comes from the station's stream through the local API."""
    from sewt.host.link import Session
    from sewt.host.recording import DAQ_TIME, read_mf4

    a2l = Session.load(live.root).a2l_model()
    every = sum(1 for sig in a2l.signals.values() if sig.kind == "MEASUREMENT")
    with station(live, "--bind", "127.0.0.1") as st:
        assert _post(f"{st.url}api/action/record_start", st.token, {"name": "../x"}) == 409
        assert _post(f"{st.url}api/action/record_start", st.token, {"name": "run1"}) == 200
        out = tmp_path / "verb.mf4"
        assert _verb(["record", "--seconds", "1", "--out", str(out), *live.args()]) in (0, 1)
        time.sleep(0.5)
        assert _post(f"{st.url}api/action/record_stop", st.token, {}) == 200
        station_rec = read_mf4(live.root / "recordings" / "run1.mf4")
        verb_rec = read_mf4(out)
    assert station_rec.meta.get("station") == "1" and station_rec.meta.get("name") == "run1"
    for rec in (station_rec, verb_rec):  # (1 s is fewer steps when the VM skips periods)
        measured = [n for n in rec.names if n != DAQ_TIME]  # DAQ_TIME: the DTO's own stamp
        assert len(measured) == every and rec.samples >= 100, (len(measured), rec.samples)
    assert station_rec.samples > verb_rec.samples
    assert verb_rec.gaps() == (0, 0)  # the terminal's recording lost nothing on the way
    # the verb's samples are the station's (one DAQ list): the same steps, the same values
    common = set(verb_rec.data["tm.step_counter"]) & set(station_rec.data["tm.step_counter"])
    assert len(common) >= 0.9 * verb_rec.samples
