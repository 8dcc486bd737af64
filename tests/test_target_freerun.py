"""sewt-target free-running on the 1 kHz clock: the overrun policy and the exit statistics.

No wall-clock figure is asserted (this is a shared VM); the checks count steps, overruns and
skipped periods. The DAQ feeder is a Python thread, so this build gives the DAQ messages a
500 ms timeout: a scheduling hiccup of the feeder must not be what the test measures. For the
same reason the step-gap limit and the watchdog get 1 s here (tests/test_target_timing.py
tests them at their own limits).
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from pathlib import Path

import can
import pytest
from slow_daq import slow_daq_config

from sewt.codegen.build_target import build_target
from sewt.codegen.config import Config
from sewt.codegen.interfaces import CanDaq, build_interfaces
from sewt.codegen.pipeline import Layout, ensure_built
from sewt.host.target_lockstep import (
    TargetProcess,
    daq_frames,
    make_sysfs_tree,
    read_pulses,
    wait_for,
)

NEUTRAL = [760000] * 4


@pytest.fixture(scope="module")
def slow_daq_cfg(tmp_path_factory: pytest.TempPathFactory) -> Config:
    return slow_daq_config(tmp_path_factory.mktemp("slowdaq"))


@pytest.fixture(scope="module")
def exe(slow_daq_cfg: Config, tmp_path_factory: pytest.TempPathFactory) -> Path:
    layout = Layout(tmp_path_factory.mktemp("freerun"))
    ensure_built(slow_daq_cfg, layout)
    return build_target(layout.gen, layout.root, "cc")


class Feeder:
    """DAQ frames every millisecond or so, from a thread, until stopped."""

    def __init__(self, t: TargetProcess, daq: CanDaq) -> None:
        self.t, self.frames = t, daq_frames(daq, {ch: 100 for ch in
                                                  ["balance_mx", "acc1", "acc2", "acc3", "acc4"]})
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.run, daemon=True)

    def run(self) -> None:
        assert self.t.bus is not None
        while not self.stop.wait(0.001):
            try:
                self.t.bus.send_batch(self.frames)
            except (can.CanError, OSError):
                return  # the target (and its bus) went away: the test is ending


@pytest.fixture
def running(exe: Path, slow_daq_cfg: Config, tmp_path: Path) -> Iterator[TargetProcess]:
    root = make_sysfs_tree(tmp_path / "pwm")
    t = TargetProcess(exe, f"sysfs:{root}", lockstep=False,
                      extra_args=["--allow-inject", "--overrun-limit", "20",
                                  "--max-step-gap-ms", "1000", "--watchdog-ms", "1000"])
    t.start()
    feeder = Feeder(t, build_interfaces(slow_daq_cfg).can)
    feeder.thread.start()
    try:
        yield t
    finally:
        feeder.stop.set()
        feeder.thread.join()
        t.stop()


def state(t: TargetProcess) -> str:
    return t.status()["state"]


def test_slow_steps_trip_the_overrun_limit_and_skip_missed_periods(running: TargetProcess) -> None:
    t = running
    t.set_operator(0.2617993877991494, 1.0, 1.0)
    assert wait_for(lambda: int(t.status()["can_frames"]) > 20)
    t.command("arm")
    assert wait_for(lambda: state(t) == "ACTIVE"), t.status()
    assert wait_for(lambda: read_pulses(Path(t.pwm[6:])) != NEUTRAL)
    before = t.status()
    # 30 steps of 3 ms each in a 1 ms period; the limit (20) is well above what this VM's
    # own hiccups produce, so the fault is the injected one
    t.command("inject slow 3000 30")
    assert wait_for(lambda: int(t.status()["step"]) >= int(before["step"]) + 60)
    st = t.status()
    assert st["state"] == "FAULT" and "OVERRUN" in st["faults"], st
    assert read_pulses(Path(t.pwm[6:])) == NEUTRAL
    overruns = int(st["overruns"]) - int(before["overruns"])
    skipped = int(st["skipped"]) - int(before["skipped"])
    assert overruns >= 30 and int(st["max_consecutive"]) >= 20
    # every 3 ms step ate at least 3 period starts; they were skipped, not run back to back
    assert skipped >= 3 * 30
    t.command("ack")  # the overruns are over: acknowledged
    assert wait_for(lambda: state(t) == "DISARMED"), t.status()


def test_statistics_are_printed_at_exit(running: TargetProcess) -> None:
    assert wait_for(lambda: int(running.status()["step"]) > 200)
    out = running.stop()
    for line in ("steps,", "overruns", "TET [us]: n=", "TET histogram [us]:",
                 "wake latency [us]: n=", "period jitter [us]: n="):
        assert line in out, out
    assert read_pulses(Path(running.pwm[6:])) == NEUTRAL


def test_warns_and_runs_when_real_time_is_refused(exe: Path, tmp_path: Path) -> None:
    """Without CAP_SYS_NICE / CAP_IPC_LOCK (dropped here if we are root) it still runs."""
    import os
    import shutil
    import subprocess

    from sewt.host.target_lockstep import free_udp_port

    prefix: list[str] = []
    if os.geteuid() == 0:
        if not (shutil.which("setpriv") and shutil.which("prlimit")):
            pytest.skip("running as root without setpriv/prlimit to drop the privileges")
        prefix = ["setpriv", "--inh-caps=-all", "--bounding-set=-all", "--",
                  "prlimit", "--memlock=0:0", "--rtprio=0:0", "--"]
    root = make_sysfs_tree(tmp_path / "pwm")
    res = subprocess.run([*prefix, str(exe), "--pwm", f"sysfs:{root}",
                          "--can", f"udp:127.0.0.1:{free_udp_port()}",
                          "--cmd", f"127.0.0.1:{free_udp_port()}", "--steps", "50"],
                         capture_output=True, text=True, timeout=30)
    if prefix and res.returncode != 0 and res.stderr.startswith(("setpriv", "prlimit")):
        pytest.skip(f"cannot drop privileges here: {res.stderr.strip()[:200]}")
    assert res.returncode == 0, res.stderr
    assert "sewt-target: warning: not real-time:" in res.stderr
    assert "SCHED_FIFO 80 refused" in res.stderr
    assert "50 steps" in res.stdout
