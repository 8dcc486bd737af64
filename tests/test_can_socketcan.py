"""The SocketCAN backend, where the kernel has one.

This machine refuses AF_CAN (errno 97) and has no vcan module, so the backend is compiled
(every `sewt-target` build links it) but exercised only where `vcan0` exists:
    sudo modprobe vcan && sudo ip link add vcan0 type vcan && sudo ip link set up vcan0
"""

from __future__ import annotations

import socket
from pathlib import Path

import can
import pytest

from sewt.codegen.build_target import build_target
from sewt.codegen.config import Config
from sewt.codegen.interfaces import build_interfaces
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import Layout
from sewt.host.target_lockstep import TargetProcess, daq_frames, make_sysfs_tree


def _socketcan_reason() -> str | None:
    family = getattr(socket, "AF_CAN", None)
    if family is None:
        return "Python was built without AF_CAN"
    try:
        socket.socket(family, socket.SOCK_RAW, socket.CAN_RAW).close()
    except OSError as exc:
        return f"this kernel has no SocketCAN (AF_CAN: {exc.strerror}, errno {exc.errno})"
    if not Path("/sys/class/net/vcan0").exists():
        return "no vcan0 interface (modprobe vcan; ip link add vcan0 type vcan)"
    return None


REASON = _socketcan_reason()


@pytest.mark.skipif(REASON is not None, reason=REASON or "")
def test_daq_frames_over_socketcan(default_lib: ModelLibrary, default_layout: Layout,
                                   tmp_path: Path) -> None:
    exe = build_target(default_layout.gen, default_layout.root, "cc")
    root = make_sysfs_tree(tmp_path / "pwm")
    # the last --can wins: SocketCAN instead of the driver's default UDP port
    t = TargetProcess(exe, f"sysfs:{root}", lockstep=True,
                      extra_args=["--can", "socketcan:vcan0"])
    with t, can.Bus(interface="socketcan", channel="vcan0") as bus:
        daq = build_interfaces(Config()).can
        for msg in daq_frames(daq, dict.fromkeys(["balance_mx", "acc1", "acc2", "acc3", "acc4"],
                                                 5)):
            bus.send(msg)
        t.frames_sent = len(daq.messages)  # the tick waits for them
        t.command("arm")
        r = t.tick()
        assert r.state == "ARMED"
        assert t.status()["can_frames"] == str(len(daq.messages))


def test_socketcan_backend_is_linked_into_every_build(default_lib: ModelLibrary,
                                                      default_layout: Layout) -> None:
    exe = build_target(default_layout.gen, default_layout.root, "cc")
    assert b"socketcan:" in exe.read_bytes()
    assert b"socket(PF_CAN)" in exe.read_bytes()
