"""Host pieces: recordings (gaps, MDF4 round trip), the monitor's view, the scenario
metric, the session file; the keys of `fly` against a real sewt-target on loopback."""

from __future__ import annotations

import math
import socket
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from sewt.codegen.build_target import build_target
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import Layout
from sewt.errors import UserError
from sewt.host.commands.load import READY
from sewt.host.link import Session, fault_names, state_name
from sewt.host.live_scenario import gla_metrics
from sewt.host.monitor import SIGNALS, frame, horizon
from sewt.host.recording import COUNTER, LiveCount, Recording, read_mf4, write_csv, write_mf4
from sewt.host.target_lockstep import free_udp_port
from sewt.host.xcp_client import A2l, XcpClient


def _rec(counter: list[int]) -> Recording:
    c = np.array(counter, dtype=float)
    return Recording([COUNTER, "phi_rad"], {COUNTER: "", "phi_rad": "rad"},
                     {COUNTER: c, "phi_rad": np.sin(c)}, {"definition_sha256": "ab" * 32})


def test_gaps_count_lost_samples_from_the_step_counter() -> None:
    assert _rec([5, 6, 7, 8]).gaps() == (0, 0)
    assert _rec([5, 6, 9, 10, 12]).gaps() == (2, 3)
    live = LiveCount()
    live.add([1, 2, 3])
    live.add([5, 6])
    assert (live.samples, live.gaps, live.lost) == (5, 1, 1)


def test_mdf4_round_trip_keeps_units_samples_and_metadata(tmp_path: Path) -> None:
    rec = _rec(list(range(100, 1100)))
    rec.meta["design"] = "robust <&> test"
    write_mf4(rec, tmp_path / "r.mf4")
    back = read_mf4(tmp_path / "r.mf4")
    assert back.samples == 1000 and back.units["phi_rad"] == "rad"
    assert np.array_equal(back.data["phi_rad"], rec.data["phi_rad"])
    assert back.t_s[-1] == pytest.approx(0.999)
    assert back.meta["design"] == "robust <&> test"  # escaped in the XML header, read back
    assert back.meta["definition_sha256"] == "ab" * 32
    write_csv(rec, tmp_path / "r.csv")
    lines = (tmp_path / "r.csv").read_text().splitlines()
    # one header row, name and unit in one cell (a unit-less channel declared dimensionless)
    assert lines[0] == f"t_s [s],{COUNTER} [1],phi_rad [rad]" and len(lines) == 1001


def test_reading_something_else_is_a_user_error(tmp_path: Path) -> None:
    (tmp_path / "x.mf4").write_text("not mdf")
    with pytest.raises(UserError, match="not an MDF4 file"):
        read_mf4(tmp_path / "x.mf4")
    with pytest.raises(UserError, match="no such recording"):
        read_mf4(tmp_path / "missing.mf4")


def test_horizon_tilts_against_the_bank() -> None:
    level = horizon(0.0)
    mid = len(level) // 2
    assert level[mid].count("=") == len(level[mid]) - 2 - 9 and "o" in level[mid]
    right = horizon(math.radians(30))  # right wing down: ground rises on the left
    assert right[-1].startswith("|.") and right[0].endswith("  |")
    assert right[2].index("=") < right[6].index("=") or "=" not in right[2]


def test_frame_and_fly_help_fit_80x24() -> None:
    """`sewt fly` on an 80-column terminal: no line wraps, frame + help within 24 rows."""
    from sewt.host.commands.monitor import FLY_HELP

    v = dict.fromkeys(SIGNALS, 0.0)
    v.update({"tm.state": 4.0, "tm.faults": float(0x3F), "tm.step_counter": 8.64e8,
              "tm.tet_max_ns": 9.99e9, "tm.overruns": 1e6, "tm.skipped_periods": 1e7,
              "tm.daq_age_steps": 8.64e8, "mx_ac_nm": -1.2e6, "phi_rad": -1.0})
    lines = (frame(v, 123.4) + "\n\n" + FLY_HELP).splitlines()
    assert len(lines) <= 24 and max(len(x) for x in lines) <= 80


def test_frame_shows_every_part_in_degrees() -> None:
    v = dict.fromkeys(SIGNALS, 0.0)
    v.update({"tm.state": 3.0, "tm.faults": 0.0, "phi_rad": math.radians(12.5),
              "stick_roll_rate_rad_s": math.radians(-5), "tm.daq_fresh": 1.0,
              "tm.tet_ns": 2500.0})
    text = frame(v, 2.0)
    assert "state ACTIVE" in text and "Φ      +12.50°" in text and "stick   -5.00 °/s" in text
    assert "TET    2.5 µs mean 2.0" in text and "DAQ fresh" in text and "host link ok" in text


def test_names_of_states_and_faults() -> None:
    assert state_name(4) == "FAULT" and state_name(9) == "?9"
    assert fault_names(0x21) == "DAQ_TIMEOUT|HOST_LINK" and fault_names(0) == "none"


def test_gla_metric_of_a_known_signal() -> None:
    t = np.arange(14000) * 1e-3
    mx = np.where(t < 6.0, 2.0, 0.5) * np.sin(2 * np.pi * 8.5 * t) + 3.0  # offset ignored
    d = {"mx_wt_nm": mx, **{f"flap{i}_cmd_rad": np.zeros_like(t) for i in range(1, 5)}}
    m = gla_metrics(t, d, 6.0, 14.0)
    assert m["gla_rms_reduction"] == pytest.approx(0.75, abs=1e-3)


def test_ready_line_and_session_file(tmp_path: Path) -> None:
    line = ("sewt-target: ready (free run, 1000 Hz, can udp:127.0.0.1:20000, pwm sysfs, cmd "
            f"127.0.0.1:20001, params match, xcp 5555, definition {'c' * 64})")
    m = READY.search(line)
    assert m is not None and m.group(1) == "5555" and m.group(2) == "c" * 64
    with pytest.raises(UserError, match="no target loaded"):
        Session.load(tmp_path)
    s = Session("127.0.0.1", 5555, 20001, "a.a2l", "k", "exe", "c" * 64, pid=1)
    s.save(tmp_path)
    assert Session.load(tmp_path) == s
    (tmp_path / "target.json").write_text("{")
    with pytest.raises(UserError, match="not a sewt session file"):
        Session.load(tmp_path)


@pytest.fixture(scope="module")
def live_target(default_lib: ModelLibrary, default_layout: Layout,
                tmp_path_factory: pytest.TempPathFactory) -> Iterator[XcpClient]:
    """A real sewt-target on loopback (XCP, no DAQ feed: it stays DISARMED) and an unlocked
    client: the keys of `fly` are tested against what the target stores."""
    exe = build_target(default_layout.gen, default_layout.root, "cc")
    tmp = tmp_path_factory.mktemp("fly")
    secret = bytes(range(100, 132))
    (tmp / "xcp.key").write_text(secret.hex())
    port, cmd = free_udp_port(), free_udp_port()
    target = subprocess.Popen(
        [str(exe), "--xcp", f"127.0.0.1:{port}", "--key", str(tmp / "xcp.key"), "--no-rt",
         "--pwm", f"udp:127.0.0.1:{free_udp_port()}", "--can",
         f"udp:127.0.0.1:{free_udp_port()}", "--cmd", f"127.0.0.1:{cmd}", "--duration", "120"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert target.stdout is not None and "sewt-target: ready" in target.stdout.readline()
        a2l = A2l.load(exe.parent / "sewt-target.a2l")
        a2l.port = port
        with XcpClient(a2l, secret) as x:
            x.unlock()
            yield x
    finally:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            sock.sendto(b"quit", ("127.0.0.1", cmd))
        target.communicate(timeout=20)


def _committed(x: XcpClient, name: str, want: float) -> float:
    """The value once the target committed it (the next step); a guard, not a timing."""
    end = time.monotonic() + 10.0
    v = x.read(f"host_cmd.{name}")
    while v != want and time.monotonic() < end:
        v = x.read(f"host_cmd.{name}")
    return v


def test_fly_keys(live_target: XcpClient) -> None:
    import curses

    from sewt.host.commands.monitor import _fly_key

    x = live_target
    arms = x.read("cmd_arm_count")
    assert _fly_key(x, curses.KEY_RIGHT, 0.0, 2.5, 15.0) == 2.5
    assert _fly_key(x, curses.KEY_LEFT, -14.0, 2.5, 15.0) == -15.0
    assert _fly_key(x, ord(" "), 7.5, 2.5, 15.0) == 0.0
    assert _fly_key(x, ord("a"), 1.0, 2.5, 15.0) == 1.0
    assert _committed(x, "arm_count", arms + 1.0) == arms + 1.0  # one arm request
    assert x.read("tm.state") == 1.0  # DISARMED: no DAQ, no supervision here, refused
    _fly_key(x, ord("c"), 0.0, 2.5, 15.0)
    assert _committed(x, "ctrl_enable", 1.0) == 1.0
    _fly_key(x, ord("c"), 0.0, 2.5, 15.0)  # toggles back
    assert _committed(x, "ctrl_enable", 0.0) == 0.0
    assert _fly_key(x, ord("q"), 0.0, 2.5, 15.0) is None
