"""sewt monitor [--once] [--seconds S]; sewt fly [--joystick DEV]

`monitor` streams every signal at 1 kHz over XCP DAQ (lost samples counted from the step
counter) and redraws the view about 5 times a second; `--once` reads one frame and exits
(no DAQ; for scripts and tests). `fly` flies the target from the keyboard (arrow keys: stick,
space: centre, a/d: arm/disarm, c/g: controller/GLA, k: ack, q: quit) or a joystick
(/dev/input/js0 when present: axis 0 is the stick), with the same view.
"""

from __future__ import annotations

import argparse
import math
import os
import struct
import sys
import time
from pathlib import Path
from typing import Any

from sewt.errors import UserError
from sewt.host.commands._common import add_build_dir
from sewt.host.link import DEG, Session, bump, connect, read, write
from sewt.host.monitor import SIGNALS, TetMean, frame
from sewt.host.xcp_client import XcpClient

CLEAR = "\x1b[H\x1b[2J"
FLY_HELP = "←/→ stick  space centre  a arm  d disarm  c ctrl  g gla  k ack  q quit"
JS_EVENT = struct.Struct("<IhBB")  # linux/joystick.h: time, value, type, number
JS_AXIS = 0x02


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("monitor", help="live terminal view of the target (1 kHz DAQ)")
    add_build_dir(p)
    p.add_argument("--once", action="store_true", help="print one frame and exit")
    p.add_argument("--seconds", type=float, default=math.inf, metavar="S",
                   help="stop after S seconds (default: until Ctrl-C)")
    p.add_argument("--interval", type=float, default=0.2, metavar="S",
                   help="redraw period (default 0.2 s)")
    p.add_argument("--plain", action="store_true",
                   help="append frames instead of redrawing the screen")
    p.set_defaults(func=run_monitor)
    p = sub.add_parser("fly", help="fly the target: arrow keys or a joystick → stick")
    add_build_dir(p)
    p.add_argument("--key", type=Path, metavar="FILE", help="seed & key secret")
    p.add_argument("--joystick", default="/dev/input/js0", metavar="DEV",
                   help="joystick device, used when present (default /dev/input/js0)")
    p.add_argument("--step", type=float, default=2.5, metavar="DEG_PER_S",
                   help="stick change per arrow key press (default 2.5 °/s)")
    p.set_defaults(func=run_fly)


def read_frame(xcp: XcpClient) -> dict[str, float]:
    return {n: read(xcp, n) for n in SIGNALS}


def run_monitor(args: argparse.Namespace) -> int:
    from sewt.host.recording import LiveCount, measurements, record

    session = Session.load(args.build_dir)
    with connect(session) as xcp:
        if args.once:
            print(frame(read_frame(xcp)))
            return 0
        tet = TetMean()
        last = [0.0]
        clear = "" if args.plain or not sys.stdout.isatty() else CLEAR

        def show(v: dict[str, float], count: LiveCount) -> None:
            now = time.monotonic()
            if now - last[0] < args.interval:
                return
            last[0] = now
            print(f"{clear}{frame(v, tet.update(v))}\nDAQ {count.samples} samples, "
                  f"{count.lost} lost in {count.gaps} gaps", flush=True)

        try:
            rec = record(xcp, measurements(xcp), args.seconds, live=show, keep=False)
        except KeyboardInterrupt:
            return 0
    print(f"monitor: {rec.meta['samples']} samples at 1 kHz, {rec.meta['lost']} lost in "
          f"{rec.meta['gaps']} gaps (step counter check)")
    return 0 if rec.meta["lost"] == "0" else 1


class Joystick:
    """/dev/input/js0 read without blocking; axis 0 in [-1, 1]."""

    def __init__(self, path: str) -> None:
        self.fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        self.x = 0.0

    def poll(self) -> float:
        while True:
            try:
                data = os.read(self.fd, JS_EVENT.size)
            except BlockingIOError:
                return self.x
            if len(data) < JS_EVENT.size:
                return self.x
            _, value, kind, number = JS_EVENT.unpack(data)
            if kind & JS_AXIS and number == 0:
                self.x = value / 32767.0


def _fly_key(xcp: XcpClient, ch: int, stick: float, step: float, limit: float) -> float | None:
    """Apply one key; the new stick (°/s), or None to quit."""
    import curses

    if ch in (ord("q"), 27):
        return None
    if ch == curses.KEY_LEFT:
        stick = max(-limit, stick - step)
    elif ch == curses.KEY_RIGHT:
        stick = min(limit, stick + step)
    elif ch == ord(" "):
        stick = 0.0
    elif ch in (ord("a"), ord("d"), ord("k")):
        bump(xcp, {"a": "cmd_arm_count", "d": "cmd_disarm_count", "k": "cmd_ack_count"}[chr(ch)])
    elif ch in (ord("c"), ord("g")):
        name = "cmd_ctrl_enable" if ch == ord("c") else "cmd_gla_enable"
        write(xcp, name, 0.0 if read(xcp, name) else 1.0)
    return stick


def _fly(screen: Any, xcp: XcpClient, args: argparse.Namespace, joy: Joystick | None) -> None:
    import curses

    curses.curs_set(0)
    screen.nodelay(True)
    screen.keypad(True)
    limit = xcp.a2l["cmd_stick_roll_rate_rad_s"].hi / DEG
    stick, sent = 0.0, math.nan
    tet = TetMean()
    while True:
        ch = screen.getch()
        if ch != -1:
            new = _fly_key(xcp, ch, stick, args.step, limit)
            if new is None:
                break
            stick = new
        if joy is not None:
            stick = round(joy.poll() * limit, 2)
        if stick != sent:
            write(xcp, "cmd_stick_roll_rate_rad_s", stick * DEG)
            sent = stick
        v = read_frame(xcp)
        screen.erase()
        screen.addstr(0, 0, frame(v, tet.update(v)) + f"\n\n{FLY_HELP}")
        screen.refresh()
        time.sleep(0.05)  # also keeps the XCP link alive


def run_fly(args: argparse.Namespace) -> int:
    import curses

    if not sys.stdin.isatty():
        raise UserError("fly needs an interactive terminal")
    session = Session.load(args.build_dir)
    joy = Joystick(args.joystick) if os.path.exists(args.joystick) else None
    with connect(session, unlock=True, key_file=args.key) as xcp:
        try:
            curses.wrapper(_fly, xcp, args, joy)
        finally:
            write(xcp, "cmd_stick_roll_rate_rad_s", 0.0)  # a released stick
    return 0
