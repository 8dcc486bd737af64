"""The C virtual wind tunnel (sewt-vwt) as a real process: control port, CAN the target
decodes, neutral on PWM silence, and lockstep co-simulation with sewt-target against the SIL
trace, bit for bit."""

from __future__ import annotations

import signal
import socket
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from sewt.codegen.build import default_cc
from sewt.codegen.build_target import build_target
from sewt.codegen.build_vwt import build_vwt
from sewt.codegen.config import Config
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import Layout
from sewt.host.c_vwt import CosimTrace, VwtProcess, cosim
from sewt.host.sil import runner, scenarios
from sewt.host.target_lockstep import TargetProcess, free_udp_port, parse_reply, wait_for
from sewt.host.wing import load_wing


@pytest.fixture(scope="module")
def built(default_layout: Layout, default_lib: ModelLibrary) -> tuple[Path, Path]:
    cc = default_cc()
    target = build_target(default_layout.gen, default_layout.root, cc, a2l=False)
    return target, build_vwt(default_layout.gen, default_layout.root, cc)


@pytest.fixture(scope="module")
def slow_built(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """sewt-target with 500 ms DAQ timeouts (tests/slow_daq.py): a free-running test on this
    loaded VM must fault only where it means to."""
    from slow_daq import slow_daq_config

    from sewt.codegen.pipeline import ensure_built

    d = tmp_path_factory.mktemp("vwt_c_slow")
    layout = Layout(d / "build")
    ensure_built(slow_daq_config(d), layout)
    cc = default_cc()
    return (build_target(layout.gen, layout.root, cc, a2l=False),
            build_vwt(layout.gen, layout.root, cc))


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def first_difference(name: str, got: np.ndarray, want: np.ndarray,
                     signals: list[str]) -> str | None:
    """'step k, signal s: got 0x... want 0x...' for the first differing bit pattern."""
    got, want = np.atleast_2d(got), np.atleast_2d(want)
    assert got.shape == want.shape, (name, got.shape, want.shape)
    diff = _bits(got) != _bits(want)
    if not diff.any():
        return None
    k, i = (int(v) for v in np.argwhere(diff)[0])
    return (f"{name}: first mismatch at step {k}, signal {signals[i]}: live "
            f"0x{int(_bits(got)[k, i]):016x} ({got[k, i]!r}) vs SIL "
            f"0x{int(_bits(want)[k, i]):016x} ({want[k, i]!r}); {int(diff.sum())} differ")


def compare(trace: CosimTrace, tr: runner.Trace) -> list[str]:
    model_names = list(tr.model_out)
    live_out = np.array([r.outputs for r in trace.target])
    sil_out = np.column_stack([tr.model_out[n] for n in model_names])
    last = np.array([s.out[-1] for s in trace.tunnel])
    applied = np.vstack([np.zeros((1, 4)), last[:-1, 12:16]])  # held at the step's start
    checks = [
        first_difference("model outputs (sewt-target)", live_out, sil_out, model_names),
        first_difference("wing-root moments (sewt-vwt)", last[:, 10:12],
                         np.column_stack([tr.m_wr_x_nm, tr.m_wr_y_nm]), ["m_wr_x", "m_wr_y"]),
        first_difference("flap angles applied (sewt-vwt)", applied, tr.flap_applied_rad,
                         [f"flap{i}" for i in range(1, 5)]),
    ]
    return [c for c in checks if c is not None]


def test_lockstep_target_and_c_vwt_give_the_sil_trace_bit_for_bit(
        built: tuple[Path, Path], default_lib: ModelLibrary) -> None:
    """Scenario 3 shortened (gust ramp, controller and GLA switched on at 1.5 s, 3 s): the
    live processes in lockstep against the SIL on the same library, every model output,
    the wing-root moments and the applied flap angles, by bit pattern."""
    target_exe, vwt_exe = built
    cfg = Config()
    sc = scenarios.harmonic_gust(load_wing().gust_amplitude_m_s, 8.5, t_switch=1.5,
                                 duration=3.0)
    tr = runner.run(cfg, load_wing(), sc, (default_lib.instance("model"),
                                           default_lib.instance("pwm_map")))
    live = cosim(target_exe, vwt_exe, sc, cfg.timing.ts_s)
    assert all(r.state in ("ARMED", "ACTIVE") for r in live.target)
    assert live.target[-1].state == "ACTIVE"
    # the loop did something: GLA flaps moved, the gust reached the wing
    assert np.ptp(tr.model_out["flap3_cmd_rad"]) > 1e-3 and np.ptp(tr.m_wr_x_nm) > 1.0
    # the tunnel took the very pulses the target wrote in the same step
    assert all(s.pulse_ns == [float(p) for p in r.pulse_ns]
               for s, r in zip(live.tunnel, live.target, strict=True))
    problems = compare(live, tr)
    assert not problems, "\n".join(problems)


def test_sil_wing_is_the_library_wing_and_the_casadi_wing_bit_for_bit(
        default_lib: ModelLibrary) -> None:
    """The SIL's wing from the library (C) and from CasADi's evaluation of the definition give
    the same trace: 'same wing code' whichever the SIL runs."""
    cfg = Config()
    sc = scenarios.harmonic_gust(0.5, 8.5, t_switch=0.3, duration=0.6)
    inst = (default_lib.instance("model"), default_lib.instance("pwm_map"))
    lib_wing = runner.wing_instance(cfg, load_wing(), inst[0])
    assert type(lib_wing).__name__ == "BlockInstance"
    a = runner.run(cfg, load_wing(), sc, inst)
    b = runner.run(cfg, load_wing(), sc, runner.casadi_instances(cfg))
    assert np.array_equal(_bits(a.m_wr_x_nm), _bits(b.m_wr_x_nm))
    assert np.array_equal(_bits(a.flap_applied_rad), _bits(b.flap_applied_rad))


def _ask(sock: socket.socket, port: int, text: str) -> str:
    sock.sendto(text.encode(), ("127.0.0.1", port))
    return sock.recv(8192).decode()


def test_c_vwt_answers_its_control_port(built: tuple[Path, Path]) -> None:
    _, vwt_exe = built
    with VwtProcess(vwt_exe, free_udp_port(), extra_args=["--no-rt"]) as v, \
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.settimeout(5.0)
        assert "engine c" in v.ready
        st = parse_reply(_ask(sock, v.control_port, "status"))
        assert st["gust"] == "off" and st["gust_hz"] == "8.5" and st["gust_amp_m_s"] == "0.5"
        assert parse_reply(_ask(sock, v.control_port, "gust hz 7.25"))["gust_hz"] == "7.25"
        assert parse_reply(_ask(sock, v.control_port, "gust amp 0.3"))["gust_amp_m_s"] == "0.3"
        assert parse_reply(_ask(sock, v.control_port, "gust on"))["gust"] == "on"
        assert _ask(sock, v.control_port, "gust hz 0").startswith("error: expected a positive")
        assert _ask(sock, v.control_port, "gust amp -1").startswith("error: expected a non-neg")
        assert _ask(sock, v.control_port, "fly away").startswith("error: unknown command")
        from sewt.host.sil.scenarios import ENGAGE_BIAS  # scenario 4's, full-precision hex

        full = "bias " + ",".join(float(b).hex() for b in ENGAGE_BIAS)
        assert not _ask(sock, v.control_port, full).startswith("error"), full
        assert _ask(sock, v.control_port, "bias 1,2").startswith("error: bias takes 5")
        assert not _ask(sock, v.control_port, "bias 0,0,0,0,0").startswith("error")
        assert parse_reply(_ask(sock, v.control_port, "gust off"))["gust"] == "off"
        st = parse_reply(_ask(sock, v.control_port, "status"))
        assert st["gust_hz"] == "7.25" and int(st["samples"]) > 0  # it runs on its clock
        assert set(st) >= {"late", "skipped", "frames", "pwm", "pwm_rejected", "failsafe",
                           "failsafe_silence_ms", "flaps_deg", "max_late_us", "stalls"}
        sock.sendto(b"quit", ("127.0.0.1", v.control_port))
        assert v.proc is not None and v.proc.wait(timeout=10) == 0
        out = v.stop()
    assert "vwt stopped: samples=" in out


def test_c_vwt_streams_can_the_target_decodes_and_goes_neutral_when_the_target_dies(
        slow_built: tuple[Path, Path]) -> None:
    """Free run, real processes: the target (its own watchdog off) decodes the tunnel's DAQ,
    is armed and flies the flaps off neutral; kill -9 of the target: the tunnel's PWM goes
    silent and the flaps go neutral (failsafe counted, the silence measured)."""
    target_exe, vwt_exe = slow_built
    can_port, pwm_port = free_udp_port(), free_udp_port()
    target = TargetProcess(target_exe, f"udp:127.0.0.1:{pwm_port}", lockstep=False,
                           can_port=can_port,
                           extra_args=["--no-rt", "--watchdog-ms", "0", "--overrun-limit", "0",
                                       "--max-step-gap-ms", "5000", "--duration", "120"])
    with VwtProcess(vwt_exe, can_port, pwm_port=pwm_port,
                    extra_args=["--no-rt", "--pwm-failsafe-ms", "20"]) as v:
        target.start()
        try:
            assert wait_for(lambda: target.status()["fresh"] == "1,1", 20.0)
            assert wait_for(lambda: int(target.status()["daq_frames"].split(",")[0]) > 100)
            st = target.status()
            assert st["unknown_id"] == "0" and st["bad_dlc"] == "0" and st["out_of_range"] == "0"
            for text in (f"stick {0.2617993877991494.hex()}", "ctrl 1", "gla 1", "arm"):
                target.command(text)
            moved = wait_for(
                lambda: v.status()["flaps_deg"] != "0.000,0.000,0.000,0.000", 20.0)
            assert moved, (v.status(), target.status())
            assert int(v.status()["pwm"]) > 100 and v.status()["failsafe"] == "0"
        finally:
            assert target.proc is not None
            target.proc.send_signal(signal.SIGKILL)
            target.proc.wait(timeout=10)
            target.proc = None
            target.bus.shutdown() if target.bus else None
        assert wait_for(lambda: v.status()["failsafe"] == "1", 10.0), v.status()
        assert wait_for(lambda: v.status()["flaps_deg"] == "0.000,0.000,0.000,0.000", 10.0)
        silence = float(v.status()["failsafe_silence_ms"])
        assert silence >= 20.0  # more than 20 ms, printed to 0.1 ms
        assert v.status()["pulse_ns"] == "760000,760000,760000,760000"


def test_c_vwt_goes_neutral_when_the_pwm_stops(built: tuple[Path, Path]) -> None:
    """Datagrams off neutral, then none: neutral after the configured silence, and back to
    following the datagrams when they return."""
    import struct

    _, vwt_exe = built
    with VwtProcess(vwt_exe, free_udp_port(), extra_args=["--no-rt", "--pwm-failsafe-ms",
                                                          "50"]) as v, \
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        off = struct.pack(">7I", 0x53505731, 1, 1785714, 860000, 860000, 700000, 700000)
        for _ in range(5):
            sock.sendto(off, ("127.0.0.1", v.pwm_port))
            time.sleep(0.01)
        assert wait_for(lambda: v.status()["flaps_deg"] != "0.000,0.000,0.000,0.000", 10.0)
        assert v.status()["failsafe"] == "0"
        assert wait_for(lambda: v.status()["failsafe"] == "1", 10.0)
        assert wait_for(lambda: v.status()["flaps_deg"] == "0.000,0.000,0.000,0.000", 10.0)
        # more than 50 ms of silence, printed to 0.1 ms: 50.04 ms reads "50.0"
        assert float(v.status()["failsafe_silence_ms"]) >= 50.0
        sock.sendto(b"\x00" * 28, ("127.0.0.1", v.pwm_port))  # wrong magic: rejected
        assert wait_for(lambda: v.status()["pwm_rejected"] == "1", 10.0)
        sock.sendto(off, ("127.0.0.1", v.pwm_port))
        assert wait_for(lambda: v.status()["flaps_deg"] != "0.000,0.000,0.000,0.000", 10.0)


def test_sewt_vwt_uses_the_c_engine_by_default(default_layout: Layout,
                                               tmp_path: Path) -> None:
    import sys

    ctl, pwm = free_udp_port(), free_udp_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "sewt.host.cli", "vwt", "--can", f"127.0.0.1:{free_udp_port()}",
         "--pwm-port", str(pwm), "--control-port", str(ctl), "--duration", "60", "--no-rt"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        assert "vwt ready" in line and "engine c" in line, line
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            sock.settimeout(5.0)
            assert "engine=c" in _ask(sock, ctl, "status")
            sock.sendto(b"quit", ("127.0.0.1", ctl))
        assert proc.wait(timeout=20) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.communicate()


def test_c_engine_refuses_another_wing(tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    """The C tunnel runs the wing it was generated for: another --wing is one line, exit 2,
    before anything is built or started (the Python engine takes any wing)."""
    from sewt.host.cli import main

    assert main(["vwt", "--wing", str(tmp_path / "mine.npz")]) == 2
    err = capsys.readouterr().err
    assert "--engine python" in err and len(err.strip().splitlines()) == 1
