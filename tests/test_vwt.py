"""The virtual wind tunnel: a process of its own, talking to the real sewt-target."""

from __future__ import annotations

import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from sewt.codegen.build import default_cc
from sewt.codegen.build_target import build_target
from sewt.codegen.config import Config
from sewt.codegen.interfaces import build_interfaces
from sewt.host.target_lockstep import free_udp_port, parse_reply
from sewt.host.vwt import DaqEncoder, PwmDecoder
from sewt.host.wing import WingPlant, load_wing


def test_daq_encoder_matches_cantools_scaled_decode() -> None:
    from sewt.codegen.interfaces.dbc import to_cantools

    cfg = Config()
    daq = build_interfaces(cfg).can
    db = to_cantools(daq)
    enc = DaqEncoder(daq, cfg)
    measured = np.array([12.345, -3.2, 150.0, -200.0, 0.0024])  # -200 saturates the range
    decoded = {}
    for frame in enc.frames(measured):
        decoded |= db.decode_message(frame.arbitration_id, frame.data)
    assert decoded["balance_mx"] == pytest.approx(12.345, abs=0.0025)
    assert decoded["acc3"] == pytest.approx(-32768 * 0.005)  # clipped to the raw range
    assert decoded["acc4"] == pytest.approx(0.0)  # rounds to the nearest count


def test_pwm_decoder_inverts_the_pwm_map(default_lib) -> None:
    pwm = default_lib.instance("pwm_map")
    angles = np.array([0.1, -0.2, 0.0, 0.25])
    pulses = tuple(int(v) for v in pwm.step(angles))
    back = PwmDecoder(Config()).angle(pulses)
    assert np.abs(back - angles).max() <= 1.0 / 509295.8  # within one nanosecond of pulse


def test_gust_reaches_the_balance_moment() -> None:
    plant = WingPlant(load_wing(), 1.0 / 3000.0)
    still = [plant.step(np.zeros(4), 0.0).mx_wt_nm for _ in range(3000)]
    plant.reset()
    gusty = [plant.step(np.zeros(4), 0.5 * np.sin(2 * np.pi * 8.5 * k / 3000.0)).mx_wt_nm
             for k in range(3000)]
    assert np.ptp(still) == 0.0 and np.ptp(gusty[1500:]) > 0.1


def _ask(sock: socket.socket, port: int, text: str) -> dict[str, str]:
    sock.sendto(text.encode(), ("127.0.0.1", port))
    return parse_reply(sock.recv(4096).decode())


def test_vwt_and_target_close_the_loop(default_lib, default_layout) -> None:
    exe = build_target(default_layout.gen, default_layout.root, default_cc())
    can_port, cmd_port, pwm_port, ctl_port = (free_udp_port() for _ in range(4))
    target = subprocess.Popen(
        [str(exe), "--can", f"udp:127.0.0.1:{can_port}", "--pwm", f"udp:127.0.0.1:{pwm_port}",
         "--cmd", f"127.0.0.1:{cmd_port}", "--no-rt", "--duration", "60"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    vwt = subprocess.Popen(
        [sys.executable, "-m", "sewt.host.cli", "vwt", "--can", f"127.0.0.1:{can_port}",
         "--pwm-port", str(pwm_port), "--control-port", str(ctl_port), "--gust-on",
         "--duration", "60"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.settimeout(2.0)
    try:
        assert vwt.stdout is not None and "vwt ready" in vwt.stdout.readline()
        deadline = time.monotonic() + 20
        status = _ask(sock, cmd_port, "status")
        while int(status["can_frames"]) < 3000 and time.monotonic() < deadline:
            time.sleep(0.2)
            status = _ask(sock, cmd_port, "status")
        assert int(status["can_frames"]) >= 3000, status  # DAQ reaches the target
        tunnel = _ask(sock, ctl_port, "status")
        assert int(tunnel["pwm"]) > 100  # PWM reaches the tunnel
        assert tunnel["flaps_deg"] == "0.000,0.000,0.000,0.000"  # disarmed: neutral
        sock.sendto(b"gust hz 0", ("127.0.0.1", ctl_port))
        assert sock.recv(4096).decode().startswith("error: expected a positive number")
        assert _ask(sock, ctl_port, "status")["gust_hz"] == "8.5"  # bad value refused
    finally:
        sock.sendto(b"quit", ("127.0.0.1", ctl_port))
        sock.sendto(b"quit", ("127.0.0.1", cmd_port))
        out_v = vwt.communicate(timeout=10)[0]
        target.communicate(timeout=10)
        sock.close()
    assert "vwt stopped: samples=" in out_v
