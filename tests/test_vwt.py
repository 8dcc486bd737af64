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
        [sys.executable, "-m", "sewt.host.cli", "vwt", "--engine", "python",
         "--can", f"127.0.0.1:{can_port}",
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


def test_vwt_pwm_silence_is_neutral_like_a_servo_failsafe(tmp_path_factory) -> None:
    """sewt-target flies the tunnel's flaps off neutral, then dies (kill -9, its own watchdog
    off): the tunnel's PWM receiver, silent for more than 20 ms, puts the flaps at neutral.
    The DAQ timeout of this build is 500 ms (the tunnel is a Python process)."""
    import json
    import signal

    from sewt.codegen.interfaces.can_daq import default_layout, layout_to_dict
    from sewt.codegen.pipeline import Layout, ensure_built

    d = tmp_path_factory.mktemp("vwt_failsafe")
    layout = layout_to_dict(default_layout())
    for m in layout["messages"]:
        m["timeout_ms"] = 500.0
    (d / "layout.json").write_text(json.dumps(layout))
    cfg = Config.model_validate({"daq": {"can_layout": str(d / "layout.json")}})
    built = Layout(d / "build")
    ensure_built(cfg, built)
    exe = build_target(built.gen, built.root, default_cc())
    can_port, cmd_port, pwm_port, ctl_port = (free_udp_port() for _ in range(4))
    vwt = subprocess.Popen(
        [sys.executable, "-m", "sewt.host.cli", "vwt", "--engine", "python",
         "--can", f"127.0.0.1:{can_port}",
         "--pwm-port", str(pwm_port), "--control-port", str(ctl_port), "--duration", "60"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    target = subprocess.Popen(
        [str(exe), "--can", f"udp:127.0.0.1:{can_port}", "--pwm", f"udp:127.0.0.1:{pwm_port}",
         "--cmd", f"127.0.0.1:{cmd_port}", "--no-rt", "--duration", "60", "--watchdog-ms", "0",
         "--max-step-gap-ms", "5000", "--overrun-limit", "0"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.settimeout(2.0)

    def wait(pred, timeout_s: float = 20.0) -> bool:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end and not pred():
            time.sleep(0.05)
        return bool(pred())

    try:
        assert vwt.stdout is not None and "vwt ready" in vwt.stdout.readline()
        assert wait(lambda: _ask(sock, cmd_port, "status")["fresh"] == "1,1")
        for text in (f"stick {0.2617993877991494.hex()}", "ctrl 1", "gla 1", "arm"):
            sock.sendto(text.encode(), ("127.0.0.1", cmd_port))
        assert wait(lambda: _ask(sock, ctl_port, "status")["flaps_deg"] != "0.000,0.000,0.000,0.000"
                    ), _ask(sock, cmd_port, "status")
        before = _ask(sock, ctl_port, "status")
        assert before["failsafe"] == "0"
        target.send_signal(signal.SIGKILL)
        target.wait(timeout=10)
        assert wait(lambda: _ask(sock, ctl_port, "status")["failsafe"] == "1")
        after = _ask(sock, ctl_port, "status")
        assert after["flaps_deg"] == "0.000,0.000,0.000,0.000", after
        assert float(after["failsafe_silence_ms"]) >= 20.0, after  # its time (printed to 0.1 ms)
    finally:
        if target.poll() is None:
            target.kill()
        target.communicate(timeout=10)
        sock.sendto(b"quit", ("127.0.0.1", ctl_port))
        vwt.communicate(timeout=10)
        sock.close()


def test_python_vwt_bias_is_added_to_what_the_sensors_measure() -> None:
    """`bias h,h,h,h,h` as the C tunnel's: scenario 4's sensor bias through the control port
    (decimal or C99 hex), a malformed one refused and the bias kept."""
    from sewt.host.sil.scenarios import ENGAGE_BIAS
    from sewt.host.vwt import VirtualWindTunnel

    vwt = VirtualWindTunnel(load_wing(), Config(), f"127.0.0.1:{free_udp_port()}", 0, 0)
    try:
        reply = vwt.command("bias " + ",".join(float(b).hex() for b in ENGAGE_BIAS))
        assert not reply.startswith("error") and list(vwt.bias) == list(ENGAGE_BIAS)
        assert vwt.command("bias 1,2").startswith("error: bias takes 5")
        assert vwt.command("bias 1,2,3,4,nan").startswith("error: bias takes 5")
        assert list(vwt.bias) == list(ENGAGE_BIAS)
        sent: list[list[float]] = []
        vwt.encoder.frames = lambda measured: sent.append(list(measured)) or []  # type: ignore[method-assign]
        vwt.bus.send_batch = lambda frames: None  # type: ignore[method-assign]
        vwt.sample()  # at rest, no gust: the sensors read exactly the bias
        assert sent == [list(ENGAGE_BIAS)]
    finally:
        vwt.close()
