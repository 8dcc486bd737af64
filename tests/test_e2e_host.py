"""End to end on loopback, real processes: `sewt build` → `sewt vwt` + sewt-target (UDP PWM,
XCP) → `sewt load` → the operator verbs → scenario 3 live → MDF4 → plot.

The build here uses a DAQ timeout of 1 s instead of 5 ms (a CAN layout file with
timeout_ms = 1000): the virtual wind tunnel is a Python process at 3 kHz, and on this shared
2-core VM it stalls for up to ~0.3 s, which with the real 5 ms is (correctly) a DAQ_TIMEOUT
fault that would end the scenario. The target runs with --overrun-limit 0 for the same
reason (VM stalls, not the step, overrun), and with a step-gap limit and a watchdog time of
1 s instead of 3 ms and 20 ms (tests/test_target_timing.py tests those). None of these
changes the dynamics the SIL computes: `sewt sil 3` with the same configuration is the
reference. No timing is asserted; only
counts and states.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import struct
import subprocess
import sys
import textwrap
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from sewt.codegen.blocks.error_controller import error_gains
from sewt.codegen.config import Config
from sewt.codegen.design_file import load_design
from sewt.codegen.interfaces.can_daq import default_layout, layout_to_dict
from sewt.host.cli import main
from sewt.host.link import Session, parse_status
from sewt.host.target_lockstep import free_udp_port

GLA_MARGIN = 0.05  # |live − SIL| of gla_rms_reduction (measured: 0.719 live vs 0.721 SIL)
# the default design's outer-loop gain, as the target starts with it: tests that change it
# set it back (arming refuses parameters that differ from the manifest)
K_RATE = error_gains(Config(), load_design(Config().inner_loop.design_file, 0.001))["k_rate_1_s"]
LOST_TIME_S = 0.028  # 0.2 % of scenario 3's 14 s: what a live run may lose and be judged


@dataclass
class Rig:
    root: Path
    config: Path
    can_port: int
    pwm_port: int
    vwt_port: int
    cmd_port: int
    xcp_port: int
    vwt: subprocess.Popen[str]

    def args(self) -> list[str]:
        return ["--build-dir", str(self.root)]

    def ask(self, port: int, text: str) -> dict[str, str]:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            sock.settimeout(3.0)
            sock.sendto(text.encode(), ("127.0.0.1", port))
            return parse_status(sock.recv(4096).decode())

    def target(self) -> dict[str, str]:
        return self.ask(self.cmd_port, "status")

    def tunnel(self) -> dict[str, str]:
        return self.ask(self.vwt_port, "status")


def _run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    rc = main(args)
    out, err = capsys.readouterr()
    return rc, out, err


def _wait(cond: object, timeout_s: float = 10.0) -> bool:
    assert callable(cond)
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.05)
    return bool(cond())


@pytest.fixture(scope="module")
def rig(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Rig]:
    root = tmp_path_factory.mktemp("e2e")
    layout = layout_to_dict(default_layout())
    for m in layout["messages"]:
        m["timeout_ms"] = 1000.0
    (root / "layout.json").write_text(json.dumps(layout))
    config = root / "cfg.toml"
    config.write_text(f'[daq]\ncan_layout = "{root / "layout.json"}"\n')
    assert main(["build", "--config", str(config), "--build-dir", str(root)]) == 0
    assert (root / "sewt-target.a2l").is_file()
    can, pwm, ctl, cmd, xcp = (free_udp_port() for _ in range(5))
    vwt = subprocess.Popen(
        [sys.executable, "-m", "sewt.host.cli", "vwt", "--can", f"127.0.0.1:{can}",
         "--pwm-port", str(pwm), "--control-port", str(ctl), "--duration", "600",
         "--pwm-failsafe-ms", "1000"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    assert vwt.stdout is not None and "vwt ready" in vwt.stdout.readline()
    r = Rig(root, config, can, pwm, ctl, cmd, xcp, vwt)
    rc = main(["load", *r.args(), "--can", f"udp:127.0.0.1:{can}", "--pwm",
               f"udp:127.0.0.1:{pwm}", "--cmd-port", str(cmd), "--xcp-port", str(xcp),
               "--overrun-limit", "0", "--max-step-gap-ms", "1000", "--watchdog-ms", "1000",
               "--no-rt"])
    assert rc == 0
    assert _wait(lambda: r.target()["fresh"] == "1,1")  # the tunnel's DAQ reaches the target
    try:
        yield r
    finally:
        main(["load", "--stop", *r.args()])
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            sock.sendto(b"quit", ("127.0.0.1", ctl))
        try:
            vwt.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            vwt.kill()
            vwt.communicate()


def test_load_wrote_the_session_and_the_target_reports_the_manifest(rig: Rig) -> None:
    session = Session.load(rig.root)
    manifest = json.loads((rig.root / "gen" / "manifest.json").read_text())
    assert session.definition_sha256 == manifest["definition_sha256"]
    assert rig.target()["definition"] == manifest["definition_sha256"]
    key = (rig.root / "xcp.key").read_text().strip()
    assert len(key) == 64 and (rig.root / "xcp.key").stat().st_mode & 0o077 == 0
    assert rig.target()["xcp_port"] == str(rig.xcp_port)


def test_text_port_refuses_operator_commands_under_xcp(rig: Rig) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.settimeout(3.0)
        for text in (b"arm", b"stick 0.1", b"ctrl 1"):
            sock.sendto(text, ("127.0.0.1", rig.cmd_port))
            assert sock.recv(4096).decode().startswith("error: operator commands come over XCP")
    assert rig.target()["state"] == "DISARMED"


def test_reset_while_disarmed_counts_over_xcp(rig: Rig,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    before = int(rig.target()["resets"])
    rc, out, err = _run(["reset", *rig.args()], capsys)
    assert rc == 0 and out.strip() == "reset: DISARMED -> DISARMED", (out, err)
    assert _wait(lambda: int(rig.target()["resets"]) == before + 1), rig.target()


def test_wrong_key_leaves_calibration_locked_and_the_target_disarmed(
        rig: Rig, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    wrong = tmp_path / "wrong.key"
    wrong.write_text("00" * 32 + "\n")
    before = rig.target()["state"]
    rc, _, err = _run(["arm", *rig.args(), "--key", str(wrong)], capsys)
    assert rc == 2
    assert err.strip() == "sewt arm: unlock refused: wrong key (calibration stays locked)"
    rc, _, err = _run(["set", "k_rate_1_s", "4.0", *rig.args(), "--key", str(wrong)], capsys)
    assert rc == 2 and "wrong key" in err
    rc, out, _ = _run(["status", *rig.args()], capsys)  # through the agent: its own session
    assert rc == 0 and f"state={before}" in out and "host_link_lost=0" in out
    assert rig.target()["state"] == "DISARMED"
    rc, out, _ = _run(["get", "k_rate_1_s", *rig.args()], capsys)
    assert rc == 0 and out.startswith(f"k_rate_1_s = {K_RATE} ")  # unchanged


def test_get_and_set_with_bounds(rig: Rig, capsys: pytest.CaptureFixture[str]) -> None:
    rc, _, err = _run(["set", "k_rate_1_s", "1e9", *rig.args()], capsys)
    assert rc == 2 and err.count("\n") == 1 and "outside [0.0, 1000.0]" in err
    rc, _, err = _run(["set", "no_such_param", "1", *rig.args()], capsys)
    assert rc == 2 and "not a parameter" in err
    rc, _, err = _run(["stick", "40", *rig.args()], capsys)
    assert rc == 2 and "outside ±15 °/s" in err
    try:
        assert _run(["set", "k_rate_1_s", "4.5", *rig.args()], capsys)[0] == 0
        rc, out, _ = _run(["get", "k_rate_1_s", *rig.args()], capsys)
        assert rc == 0 and out.startswith("k_rate_1_s = 4.5 ")
        rc, out, _ = _run(["get", "k_rate_1_s_active", *rig.args()], capsys)
        assert out.startswith("k_rate_1_s_active = 4.5")  # committed at a step boundary
    finally:
        assert _run(["set", "k_rate_1_s", str(K_RATE), *rig.args()], capsys)[0] == 0


def test_arm_disarm_and_switches(rig: Rig, capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, _ = _run(["arm", *rig.args()], capsys)
    assert rc == 0 and out.strip() == "arm: DISARMED -> ARMED"
    assert _run(["ctrl", "on", *rig.args()], capsys)[1].startswith("ctrl on (state ACTIVE)")
    assert _run(["stick", "5", *rig.args()], capsys)[0] == 0
    assert _wait(lambda: rig.tunnel()["flaps_deg"] != "0.000,0.000,0.000,0.000")  # flying
    rc, out, _ = _run(["monitor", "--once", *rig.args()], capsys)
    assert rc == 0 and "state ACTIVE" in out and "stick   +5.00 °/s" in out
    assert _run(["stick", "0", *rig.args()], capsys)[0] == 0
    assert _run(["ctrl", "off", *rig.args()], capsys)[0] == 0
    rc, out, _ = _run(["disarm", *rig.args()], capsys)
    assert rc == 0 and out.strip().endswith("-> DISARMED")
    assert rig.target()["pulse_ns"] == "760000,760000,760000,760000"
    rc, out, _ = _run(["ack", *rig.args()], capsys)
    assert rc == 0 and out.strip() == "ack: DISARMED (no fault to acknowledge)"


def test_record_and_monitor_lose_no_samples(rig: Rig, tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    from sewt.host.recording import read_mf4

    out_file = tmp_path / "rec.mf4"
    rc, out, _ = _run(["record", "--seconds", "3", "--out", str(out_file), "--csv",
                       str(tmp_path / "rec.csv"), *rig.args()], capsys)
    assert rc == 0, out
    assert ", 0 lost in 0 gaps" in out
    rec = read_mf4(out_file)
    assert rec.samples >= 1000 and rec.gaps() == (0, 0)
    assert len(rec.names) > 120  # every measurement of the A2L
    assert rec.units["phi_rad"] == "rad" and rec.units["mx_wt_nm"] == "N*m"
    manifest = json.loads((rig.root / "gen" / "manifest.json").read_text())
    assert rec.meta["definition_sha256"] == manifest["definition_sha256"]
    assert rec.meta["design"] == manifest["design"]["name"] and rec.meta["date"]
    header = (tmp_path / "rec.csv").read_text().splitlines()[0].split(",")
    assert header[0] == "t_s [s]" and header[1].startswith("tm.step_counter [")  # name [unit]
    rc, out, _ = _run(["monitor", "--seconds", "2", "--plain", *rig.args()], capsys)
    assert rc == 0 and "samples at 1 kHz, 0 lost in 0 gaps" in out


def test_record_while_armed_goes_through_the_supervising_agent(
        rig: Rig, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The agent supervises the armed target and streams the DAQ to `record`: the link is
    never handed over, so supervision never lapses."""
    from sewt.host.recording import read_mf4

    assert _run(["arm", *rig.args()], capsys)[0] == 0
    try:
        rc, out, _ = _run(["record", "--seconds", "2", "--out", str(tmp_path / "a.mf4"),
                           *rig.args()], capsys)
        assert rc == 0 and ", 0 lost in 0 gaps" in out, out
        rec = read_mf4(tmp_path / "a.mf4")
        assert rec.samples >= 500 and set(rec.data["tm.state"]) == {2.0}  # ARMED throughout
        assert rig.target()["state"] == "ARMED"
    finally:
        assert _run(["disarm", *rig.args()], capsys)[0] == 0


HOST = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    from sewt.host.link import Session, bump, connect, wait_state, write
    s = Session.load(Path(sys.argv[1]))
    # its own key file: a direct session (the agent hands the link over), which
    # supervises the target itself: this process is the host that crashes
    with connect(s, unlock=True, key_file=Path(s.key)) as x:
        write(x, "cmd_ctrl_enable", 1.0)
        write(x, "cmd_stick_roll_rate_rad_s", 0.1)
        bump(x, "cmd_arm_count")
        print(wait_state(x, {"ACTIVE"}, 2.0), flush=True)
        while True:
            x.read("tm.step_counter")  # a live host
            time.sleep(0.05)
""")


def test_killed_host_while_armed_goes_neutral_and_latches(
        rig: Rig, capsys: pytest.CaptureFixture[str]) -> None:
    host = subprocess.Popen([sys.executable, "-c", HOST, str(rig.root)], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        assert host.stdout is not None and host.stdout.readline().strip() == "ACTIVE"
        assert _wait(lambda: rig.target()["pulse_ns"] != "760000,760000,760000,760000")
        os.kill(host.pid, signal.SIGKILL)
        host.wait()
        # the link timeout is 500 ms; the VM may stall, so wait generously and check states
        assert _wait(lambda: rig.target()["state"] == "FAULT")
        status = rig.target()  # (the agent may already supervise again: latched all the same)
        assert status["faults"] == "HOST_LINK"
        assert status["pulse_ns"] == "760000,760000,760000,760000"
        assert _wait(lambda: rig.tunnel()["flaps_deg"] == "0.000,0.000,0.000,0.000")
        time.sleep(0.2)
        assert rig.target()["state"] == "FAULT"  # latched
        # the agent takes the link back from the dead host (pre-empting its keyed session)
        rc, out, err = _run(["ack", *rig.args()], capsys)
        assert rc == 0 and out.strip() == "ack: FAULT -> DISARMED", err
        assert _run(["status", *rig.args()], capsys)[1].count("stick_deg_s=0.00") == 1
    finally:
        if host.poll() is None:
            host.kill()
            host.wait()


def _count_delta(after: dict[str, str], before: dict[str, str], keys: tuple[str, ...],
                 prefix: str) -> dict[str, int]:
    return {f"{prefix}{k}": int(after[k]) - int(before[k]) for k in keys}


@pytest.mark.slow
def test_scenario3_live_gla_reduction_agrees_with_sil(
        rig: Rig, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The live loop is the SIL's when both processes keep their time: judged on a run in
    which neither the target (skipped periods) nor the tunnel (skipped samples: a wake-up
    over 1 ms late skips the samples it missed) lost more than LOST_TIME_S of the 14 s, and
    the DAQ age the target recorded stayed within 3 steps. The GLA is a narrow resonant
    filter at 8.5 Hz (Q ≈ 60, docs/synthesis.md): a loop that loses 1.5 % of its time (205
    target periods, on this VM under load) runs it 1.5 % slow, off its band, and the live
    reduction fell to 0.56 against the SIL's 0.75, about 0.13 per 1 %; 0.2 % costs ≈ 0.03,
    within GLA_MARGIN. A disturbed run is repeated, up to three runs, as the station test
    repeats a disarm timed under a load spike; the lockstep co-simulation
    (tests/test_vwt_c.py) proves the live processes are the SIL whatever the load."""
    from sewt.host.recording import read_mf4

    rc, out, _ = _run(["sil", "3", "--json", "--config", str(rig.config), "--build-dir",
                       str(rig.root)], capsys)
    sil = json.loads(out)
    rec = tmp_path / "s3.mf4"
    disturbed: list[dict[str, float]] = []
    for _ in range(3):
        target0, tunnel0 = rig.target(), rig.tunnel()
        rc, out, err = _run(["scenario", "run", "3", "--json", "--vwt",
                             f"127.0.0.1:{rig.vwt_port}", "--out", str(rec), *rig.args()],
                            capsys)
        assert out, err  # (rc 1: the SIL's strict acceptance is not met on this VM, docs/host.md)
        live = json.loads(out)
        assert live["samples_lost"] == 0 and "FAULT" not in live["states"], err
        assert live["states"] == ["ACTIVE", "ARMED"]  # GLA off (ARMED), then on (ACTIVE)
        assert rig.target()["state"] == "DISARMED"  # the scenario disarms at its end
        kept = read_mf4(rec)
        timing: dict[str, float] = {
            **_count_delta(rig.target(), target0, ("skipped",), "target_"),
            **_count_delta(rig.tunnel(), tunnel0, ("skipped", "stalls"), "tunnel_"),
            "daq_age_max": float(kept.data["tm.daq_age_steps"][kept.t_s >= 2.0].max()),
            "gla_rms_reduction": live["gla_rms_reduction"]}
        lost_s = max(timing["target_skipped"] * 1e-3, timing["tunnel_skipped"] / 3000.0)
        if lost_s <= LOST_TIME_S and timing["daq_age_max"] <= 3:
            break
        disturbed.append(timing)
    else:
        pytest.skip(f"no run kept its time (target periods, tunnel samples skipped, DAQ age): "
                    f"{disturbed}: the live GLA figures were not judged")
    assert abs(live["gla_rms_reduction"] - sil["gla_rms_reduction"]) <= GLA_MARGIN, (
        live, sil, timing, disturbed)
    assert abs(live["mx_gust_rms_off_nm"] - sil["mx_gust_rms_off_nm"]) <= 0.1 * sil[
        "mx_gust_rms_off_nm"]
    rc, out, _ = _run(["plot", str(rec), "--out", str(tmp_path)], capsys)
    assert rc == 0
    for fig in ("s3_fig13.png", "s3_fig14.png"):
        assert (tmp_path / fig).stat().st_size > 10_000


@pytest.mark.slow
def test_live_gust_sweep_point_amplifies_no_more_than_the_sil(
        rig: Rig, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Issue 11's sweep on the live processes: `sewt scenario run 3 --gust-hz 1.6`, at the
    outer loop's hump, where the SIL's closed/open is largest (1.1595). The live figure is the
    SIL's (measured 1.1596; 1.173 against 1.165 before the RMS was taken over whole gust
    periods) and within the 1.2 bound; the tunnel played the asked frequency."""
    from sewt.host.recording import read_mf4

    _, out, _ = _run(["sil", "3", "--json", "--gust-hz", "1.6", "--config", str(rig.config),
                      "--build-dir", str(rig.root)], capsys)
    sil = 1.0 - json.loads(out)["gla_rms_reduction"]
    rec = tmp_path / "s3_1.6.mf4"
    rc, out, err = _run(["scenario", "run", "3", "--gust-hz", "1.6", "--json", "--vwt",
                         f"127.0.0.1:{rig.vwt_port}", "--out", str(rec), *rig.args()], capsys)
    assert out, err
    live = json.loads(out)
    assert rc == (0 if live["accepted"] else 1), err
    assert live["samples_lost"] == 0 and "FAULT" not in live["states"], err
    assert read_mf4(rec).meta["gust_hz"] == "1.6"
    ratio = 1.0 - live["gla_rms_reduction"]
    assert abs(ratio - sil) <= 0.01, (ratio, sil)
    assert ratio <= 1.2


class _FailingVwt:
    """The vwt's control port through a proxy that forwards `answers` requests, then
    answers none: the tunnel going away in the middle of a scenario."""

    def __init__(self, vwt_port: int, answers: int) -> None:
        import threading

        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self.vwt_port, self.left = vwt_port, answers
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        while not self.stop.is_set():
            try:
                data, peer = self.sock.recvfrom(4096)
            except OSError:
                continue
            if self.left > 0:
                self.left -= 1
                with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as up:
                    up.settimeout(2.0)
                    up.sendto(data, ("127.0.0.1", self.vwt_port))
                    self.sock.sendto(up.recv(4096), peer)

    def close(self) -> None:
        self.stop.set()
        self.thread.join()
        self.sock.close()


def test_a_scenario_stopped_by_an_error_keeps_its_samples_and_disarms(
        rig: Rig, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Scenario 3's tunnel stops answering during the gust run-up: the error is the one line
    it always was, the target is disarmed all the same, and the samples taken until then
    are in --out (stopped early), not lost with the run (issue 14)."""
    from sewt.host.recording import read_mf4

    rec = tmp_path / "s3.mf4"
    # gust off, gust hz, gust amp 0, gust on, then 10 steps of the run-up
    proxy = _FailingVwt(rig.vwt_port, answers=14)
    try:
        rc, out, err = _run(["scenario", "run", "3", "--vwt", f"127.0.0.1:{proxy.port}",
                             "--out", str(rec), *rig.args()], capsys)
    finally:
        proxy.close()
        from sewt.host.wing import load_wing

        amplitude = load_wing(None).gust_amplitude_m_s  # the tunnel as the scenario leaves it
        for text in ("gust off", f"gust amp {amplitude:g}"):
            rig.ask(rig.vwt_port, text)
    assert rc == 2
    assert err.splitlines()[-1].startswith(
        f"sewt scenario: virtual wind tunnel at 127.0.0.1:{proxy.port} does not answer"), err
    assert "Traceback" not in err
    assert f"wrote {rec}: " in out and out.rstrip().endswith("(stopped early)"), out
    kept = read_mf4(rec)
    assert kept.samples > 100 and kept.meta["stopped_early"] == "1"
    assert kept.meta["scenario"] == "3" and kept.meta["definition_sha256"]
    assert not list(tmp_path.glob(".s3.mf4*"))  # no temporary left beside it
    assert _wait(lambda: rig.target()["state"] == "DISARMED")  # disarmed despite the vwt


@pytest.mark.slow
def test_scenario4_live_engagement_is_bumpless_after_states_left_anywhere(
        rig: Rig, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The live `sewt sil 4`: a previous run leaves the model's states wherever it left them
    (here: armed with the controller on and the stick held for a second, then disarmed
    mid-roll); scenario 4 then keeps the controller off for 20 s with the stick deflected,
    the gust on and the sensors biased in the tunnel as in the SIL, and engages. Judged by
    the SIL's figures from the live 1 kHz recording: the jump always; the 2 s peak only when
    the tunnel kept up (the target's own DAQ age stayed within 3 steps around the
    engagement): a Python vwt starved on a loaded VM holds
    its samples for up to hundreds of ms, and that closed loop is another one (the test is
    then skipped, saying so, after the jump was checked)."""
    from sewt.host.recording import read_mf4
    from sewt.host.supervising import AgentError
    from sewt.host.xcp_client import send_disarm

    for verb in (["ctrl", "on"], ["stick", "10"], ["arm"]):
        with contextlib.suppress(AgentError):  # best effort: any state left is the point
            _run([*verb, *rig.args()], capsys)
    time.sleep(1.0)
    assert send_disarm("127.0.0.1", rig.xcp_port)
    assert _wait(lambda: rig.target()["state"] in ("DISARMED", "FAULT"))
    if rig.target()["state"] == "FAULT":
        _run(["ack", *rig.args()], capsys)
    rc, out, err = _run(["scenario", "run", "4", "--json", "--vwt", f"127.0.0.1:{rig.vwt_port}",
                         "--out", str(tmp_path / "s4.mf4"), *rig.args()], capsys)
    assert out, err
    live = json.loads(out)
    assert live["samples_lost"] == 0 and "FAULT" not in live["states"], (live, err)
    assert live["engage_flap_jump_deg"] <= 0.5, live
    assert rig.target()["state"] == "DISARMED"
    rec = read_mf4(tmp_path / "s4.mf4")
    t, age = rec.t_s, rec.data["tm.daq_age_steps"]
    window = (t >= live["t_engage_s"] - 0.5) & (t < live["t_engage_s"] + 2.0)
    if age[window].max() > 3:
        pytest.skip(f"the vwt was starved (DAQ age up to {age[window].max():.0f} steps): "
                    f"engage_flap_peak_deg {live['engage_flap_peak_deg']:.2f} not judged")
    assert live["engage_flap_peak_deg"] <= 5.0, live
    assert rc == 0  # accepted: the same acceptance as `sewt sil 4`


# ---- the host link under attack: supervision, forgery, squatters, keys (issue 10) ---------


def _agent(rig: Rig) -> Path:
    return rig.root / "agent.sock"


def _spoof(src_port: int, dst_port: int, payload: bytes) -> None:
    """A datagram with another socket's source port (raw socket, root): a forger on the
    host's own address."""
    from sewt.host.flood import send_spoofed

    send_spoofed(src_port, dst_port, payload)


def _frame(packet: bytes) -> bytes:
    return struct.pack("<HH", len(packet), 0) + packet


def _agent_read(rig: Rig, name: str) -> float:
    """Through the agent, whose keyed session reads with AUTH_UPLOAD: a forger's answers
    reach its socket but are never taken for a read (docs/xcp.md)."""
    from sewt.host.supervising import ask

    res = ask(_agent(rig), {"op": "read", "name": name})
    assert res.get("ok"), f"agent cannot read {name}: {res}"
    return float(res["value"])


def _start_agent(rig: Rig) -> None:
    from sewt.host.supervising import agent_alive

    subprocess.Popen([sys.executable, "-m", "sewt.host.commands.supervise", *rig.args()],
                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                     start_new_session=True)
    assert _wait(lambda: agent_alive(_agent(rig)), 60.0)


def test_a_forged_disconnect_does_not_end_the_supervised_session(
        rig: Rig, capsys: pytest.CaptureFixture[str]) -> None:
    from sewt.host.supervising import ask

    port = int(ask(_agent(rig), {"op": "ping"})["udp_port"])
    assert port > 0
    assert _run(["arm", *rig.args()], capsys)[1].strip() == "arm: DISARMED -> ARMED"
    try:
        refused = _agent_read(rig, "xcp.disconnects_refused")
        _spoof(port, rig.xcp_port, _frame(b"\xfe"))  # DISCONNECT "from the agent"
        assert _wait(lambda: _agent_read(rig, "xcp.disconnects_refused") == refused + 1)
        time.sleep(0.7)  # longer than the 500 ms link timeout: still supervised?
        status = rig.target()
        assert status["state"] == "ARMED" and status["host_link_lost"] == "0"
    finally:
        assert _run(["disarm", *rig.args()], capsys)[0] == 0


def test_forged_writes_from_the_hosts_address_move_nothing(
        rig: Rig, capsys: pytest.CaptureFixture[str]) -> None:
    """Issue 10 item 11 against the live target: while the agent's keyed session is
    unlocked, a forger on the agent's own address and port (raw socket) sends what armed
    the target before: plain SHORT_DOWNLOADs of the controller switch, the stick and the arm
    counter, and the authenticated form with a tag from a guessed session key (and a huge
    counter). All refused and counted; nothing armed, nothing switched on."""
    from sewt.host.supervising import ask
    from sewt.host.xcp_client import A2l, auth_tag

    a2l = A2l.load(rig.root / "target.a2l")
    port = int(ask(_agent(rig), {"op": "ping"})["udp_port"])
    assert port > 0
    plain = _agent_read(rig, "xcp.plain_writes_refused")
    rejected = _agent_read(rig, "xcp.auth_rejected")
    assert rig.target()["state"] == "DISARMED"
    names = ("cmd_ctrl_enable", "cmd_stick_roll_rate_rad_s", "cmd_arm_count")
    before = {n: _agent_read(rig, n) for n in names}
    writes = {"cmd_ctrl_enable": 1.0 - before["cmd_ctrl_enable"],
              "cmd_stick_roll_rate_rad_s": 0.1, "cmd_arm_count": before["cmd_arm_count"] + 1.0}
    for name, value in writes.items():
        data = struct.pack("<d", value)
        addr = a2l[name].address
        _spoof(port, rig.xcp_port, _frame(bytes([0xED, 8, 0, 0]) + struct.pack("<I", addr) + data))
        head = bytes([0xF1, 0x01, 8, 0]) + struct.pack("<II", 2**31, addr) + data
        _spoof(port, rig.xcp_port, _frame(head + auth_tag(os.urandom(32), head)))
    assert _wait(lambda: _agent_read(rig, "xcp.plain_writes_refused") == plain + 3
                 and _agent_read(rig, "xcp.auth_rejected") == rejected + 3)
    assert {n: _agent_read(rig, n) for n in names} == before
    assert rig.target()["state"] == "DISARMED"
    rc, out, _ = _run(["arm", *rig.args()], capsys)  # the keyed host's counter still works
    assert rc == 0 and out.strip() == "arm: DISARMED -> ARMED"
    assert _run(["disarm", *rig.args()], capsys)[0] == 0


def test_disarm_always_works_while_a_squatter_competes(
        rig: Rig, capsys: pytest.CaptureFixture[str]) -> None:
    """ACTIVE at a deflection; a master without the key keeps trying to take the link:
    `sewt disarm` still disarms (flaps neutral), and the target logs who disarmed."""
    assert _run(["arm", *rig.args()], capsys)[0] == 0
    assert _run(["ctrl", "on", *rig.args()], capsys)[0] == 0
    assert _run(["stick", "5", *rig.args()], capsys)[0] == 0
    assert _wait(lambda: rig.target()["pulse_ns"] != "760000,760000,760000,760000")
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as squatter:
        for _ in range(20):
            squatter.sendto(_frame(b"\xff\x00"), ("127.0.0.1", rig.xcp_port))
        rc, out, err = _run(["disarm", *rig.args()], capsys)
    assert rc == 0 and out.strip() == "disarm: ACTIVE -> DISARMED", err
    assert rig.target()["pulse_ns"] == "760000,760000,760000,760000"
    assert _wait(lambda: rig.tunnel()["flaps_deg"] == "0.000,0.000,0.000,0.000")
    assert _run(["stick", "0", *rig.args()], capsys)[0] == 0
    assert _run(["ctrl", "off", *rig.args()], capsys)[0] == 0
    log = Path(Session.load(rig.root).log).read_text()
    assert "sewt-target: DISARM over XCP from 127.0.0.1:" in log


def test_without_an_agent_arm_is_refused_and_a_keyed_verb_preempts_a_squatter(
        rig: Rig, capsys: pytest.CaptureFixture[str]) -> None:
    from sewt.host.supervising import agent_alive, ask
    from sewt.host.xcp_client import hello

    ask(_agent(rig), {"op": "quit"})
    assert _wait(lambda: not agent_alive(_agent(rig)))
    info = hello("127.0.0.1", rig.xcp_port)
    assert info is not None and not info.connected  # the agent ended its session
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as squatter:
            squatter.settimeout(3.0)
            squatter.sendto(_frame(b"\xff\x00"), ("127.0.0.1", rig.xcp_port))
            assert squatter.recv(64)[4] == 0xFF  # it holds the link, without a key
            rc, out, err = _run(["disarm", *rig.args()], capsys)  # from anyone, still
            assert rc == 0 and out.strip() == "disarm: DISARMED -> DISARMED", err
            rc, out, err = _run(["arm", *rig.args()], capsys)  # pre-empts it, then refused
            assert rc == 2
            assert err.startswith("sewt arm: arm refused (DISARMED): host link lost "
                                  "(no supervising session: start 'sewt supervise"), err
            assert squatter.recv(64)[4:6] == b"\xfd\x07"  # EV_SESSION_TERMINATED
        assert rig.target()["state"] == "DISARMED"
    finally:
        _start_agent(rig)


def test_a_second_load_never_replaces_the_key_of_the_running_target(
        rig: Rig, capsys: pytest.CaptureFixture[str]) -> None:
    key = (rig.root / "xcp.key").read_bytes()
    saved = (rig.root / "target.json").read_text()
    doc = json.loads(saved)
    doc.update(pid=0, cmd_port=free_udp_port())  # the text port does not answer
    (rig.root / "target.json").write_text(json.dumps(doc))
    try:
        rc, _, err = _run(["load", *rig.args(), "--xcp-port", str(rig.xcp_port),
                           "--cmd-port", str(rig.cmd_port), "--no-rt"], capsys)
        assert rc == 2, err
        assert f"a target is running already (a target answering XCP on 127.0.0.1:" \
               f"{rig.xcp_port}); its key stays" in err
        assert (rig.root / "xcp.key").read_bytes() == key
    finally:
        (rig.root / "target.json").write_text(saved)
    assert (rig.root / "xcp.key").stat().st_mode & 0o777 == 0o600


def test_a_switch_takes_exactly_0_or_1(rig: Rig) -> None:
    from sewt.host.link import connect
    from sewt.host.xcp_client import XcpTargetError

    with connect(Session.load(rig.root)) as xcp:  # through the agent
        with pytest.raises(XcpTargetError) as exc:
            xcp.write_unchecked("cmd_ctrl_enable", 0.5)
        assert exc.value.code == 0x22  # ERR_OUT_OF_RANGE, from the target's write check
        assert xcp.read("cmd_ctrl_enable") == 0.0
    assert rig.target()["state"] == "DISARMED" and rig.target()["faults"] == "none"


def test_guessing_the_key_is_slowed_down_and_counted(rig: Rig) -> None:
    """A brute-force loop against the live target (PREEMPT answers to anyone): after the
    free attempts the target answers ERR_RESOURCE_TEMPORARY_NOT_ACCESSIBLE (0x33) until the
    back-off has passed, and counts both. Last in the module: the back-off is global."""
    from sewt.host.xcp_client import hello

    failures = _agent_read(rig, "xcp.unlock_failures")
    answers = []
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as m:
        m.settimeout(3.0)
        for _ in range(8):
            assert hello("127.0.0.1", rig.xcp_port) is not None
            m.sendto(_frame(b"\xf1\x06\x00\x00" + os.urandom(16)), ("127.0.0.1", rig.xcp_port))
            res = m.recv(64)
            answers.append(res[5] if res[4] == 0xFE else 0)
    assert answers[:3] == [0x25] * 3 and 0x33 in answers, answers
    assert _agent_read(rig, "xcp.unlock_failures") == failures + answers.count(0x25)
    assert _agent_read(rig, "xcp.unlock_backoffs") == answers.count(0x33)
    assert rig.target()["state"] == "DISARMED"


FAKE_SSH = """#!/bin/sh
# test stand-in for ssh: -o BatchMode=yes DEST COMMAND -> run COMMAND here
shift 3
exec sh -c "$*"
"""
FAKE_SCP = """#!/bin/sh
# test stand-in for scp: -q -o BatchMode=yes FILE... DEST:DIR/ -> cp FILE... DIR/
shift 3
for last; do :; done
dir="${last#*:}"
while [ "$#" -gt 1 ]; do cp "$1" "$dir"; shift; done
"""


def test_remote_load_copies_starts_and_checks_over_ssh(
        rig: Rig, tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    """The ssh/scp path, with stand-ins that run on this machine (no second one here): what
    is copied, how the target is started detached, its ready line read back, the hash
    checked, and XCP reached at the remote host's address."""
    import shutil

    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    for name, text in (("ssh", FAKE_SSH), ("scp", FAKE_SCP)):
        (bin_dir / name).write_text(text)
        (bin_dir / name).chmod(0o755)
    monkeypatch.setenv("PATH", f"{bin_dir}:{os.environ['PATH']}")
    build = tmp_path / "build"
    build.mkdir()
    for name in ("sewt-target", "sewt-target.a2l"):
        shutil.copy2(rig.root / name, build / name)
    (build / "gen").mkdir()
    shutil.copy2(rig.root / "gen" / "manifest.json", build / "gen" / "manifest.json")
    remote = tmp_path / "remote"
    load = ["load", "--build-dir", str(build), "--remote", "lab@127.0.0.1",
            "--remote-dir", str(remote), "--xcp-port", str(free_udp_port()),
            "--cmd-port", str(free_udp_port()), "--can", f"udp:127.0.0.1:{free_udp_port()}",
            "--pwm", f"udp:127.0.0.1:{free_udp_port()}", "--no-rt", "--no-supervise"]
    rc, out, err = _run(load, capsys)
    assert rc == 0, err
    assert sorted(p.name for p in remote.iterdir()) == ["manifest.json", "sewt-target",
                                                        "sewt-target.log", "sewt-target.pid",
                                                        "xcp.key"]
    key = (build / "xcp.key").read_bytes()
    saved = (build / "target.json").read_text()
    (build / "target.json").unlink()  # even with the session lost, ssh finds the target
    rc, _, err = _run(load, capsys)
    assert rc == 2 and "a target is running already (a sewt-target process on lab@" in err
    assert (build / "xcp.key").read_bytes() == key == (remote / "xcp.key").read_bytes()
    (build / "target.json").write_text(saved)
    rc, out, err = _run([*load, "--restart"], capsys)  # stops it, then a new key
    assert rc == 0, err
    assert (build / "xcp.key").read_bytes() != key
    assert (remote / "xcp.key").read_bytes() == (build / "xcp.key").read_bytes()
    assert (remote / "xcp.key").read_text() == (build / "xcp.key").read_text()
    session = Session.load(build)
    assert session.remote == "lab@127.0.0.1" and session.host == "127.0.0.1"
    rc, out, _ = _run(["status", "--build-dir", str(build)], capsys)
    assert rc == 0 and "state=DISARMED" in out
    rc, out, _ = _run(["load", "--stop", "--build-dir", str(build)], capsys)
    assert rc == 0 and "on lab@127.0.0.1" in out
    assert _wait(lambda: "sewt-target:" in (remote / "sewt-target.log").read_text().split(
        "ready", 1)[-1])  # the exit statistics: it stopped
