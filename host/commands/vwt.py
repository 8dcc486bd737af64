"""sewt vwt: the virtual wind tunnel process (stand-in wing, DAQ over UDP CAN, PWM over UDP)."""

from __future__ import annotations

import argparse
import signal

from sewt.errors import UserError
from sewt.host.commands._common import add_config, config_of, endpoint, port, positive


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "vwt", help="run the virtual wind tunnel: the stand-in wing at 3 kHz",
        description="Play the tunnel for a target: the wing plant at 3 kHz sends the DAQ CAN "
        "frames over UDP (cannelloni format) to the target and follows the target's UDP PWM. "
        "Start sewt-target with --pwm udp:127.0.0.1:PWM_PORT. Control port commands: "
        "'gust on', 'gust off', 'gust hz X', 'gust amp X', 'bias B1,B2,B3,B4,B5' (added to the "
        "five sensors: N*m, m/s^2), 'status', 'quit'. The default "
        "engine is the generated wing in C (sewt-vwt: clock_nanosleep ABSTIME, SCHED_FIFO and "
        "mlockall when permitted); --engine python runs the Python process.",
    )
    add_config(p)
    p.add_argument("--wing", metavar="FILE", help="wing model: .toml, .mat or .npz "
                   "(default: the shipped stand-in wing)")
    p.add_argument("--can", default="127.0.0.1:20000", metavar="HOST:PORT", type=endpoint,
                   help="the target's CAN UDP port (default 127.0.0.1:20000)")
    p.add_argument("--pwm-port", type=port, default=20010, metavar="PORT",
                   help="UDP port the target sends PWM to (default 20010)")
    p.add_argument("--control-port", type=port, default=20011, metavar="PORT",
                   help="UDP control port (default 20011)")
    p.add_argument("--gust-hz", type=float, default=8.5, metavar="HZ",
                   help="gust frequency, > 0 (default 8.5 Hz; as 'gust hz X' on the control port)")
    p.add_argument("--gust-amp", type=float, metavar="M_S",
                   help="gust amplitude in m/s, >= 0 (default: the wing model's)")
    p.add_argument("--gust-on", action="store_true", help="start with the gust on")
    p.add_argument("--duration", type=positive, metavar="S",
                   help="stop after S seconds (> 0; default: until Ctrl-C or 'quit')")
    p.add_argument("--pwm-failsafe-ms", type=positive, default=20.0, metavar="MS",
                   help="no PWM datagram for this long: flaps to neutral (default 20)")
    p.add_argument("--engine", choices=["c", "python"], default="c",
                   help="c (default): the generated wing in sewt-vwt, a real-time C process "
                   "(built into build/vwt/<config hash>/ if missing); python: the Python "
                   "process (any --wing)")
    p.add_argument("--lockstep", action="store_true",
                   help="engine c: step on the control port's 'tick' instead of the clock")
    p.add_argument("--no-rt", action="store_true",
                   help="engine c: do not try mlockall / SCHED_FIFO")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from sewt.errors import UserError
    from sewt.host.vwt import _positive

    # the same rule as the control port's 'gust hz X' / 'gust amp X', before any work
    for flag, value, zero in (("--gust-hz", args.gust_hz, False),
                              ("--gust-amp", args.gust_amp, True)):
        try:
            if value is not None:
                _positive(repr(value), allow_zero=zero)
        except ValueError as exc:
            raise UserError(f"{flag}: {exc}") from None
    if args.engine == "c":
        return _run_c(args)
    if args.lockstep:
        raise UserError("--lockstep: only the C engine steps in lockstep (--engine c)")
    return _run_python(args)


def _c_args(args: argparse.Namespace, amplitude_m_s: float) -> list[str]:
    argv = ["--can", args.can, "--pwm-port", str(args.pwm_port), "--control-port",
            str(args.control_port), "--gust-hz", repr(args.gust_hz), "--gust-amp",
            repr(amplitude_m_s), "--pwm-failsafe-ms", repr(args.pwm_failsafe_ms)]
    if args.duration is not None:
        argv += ["--duration", repr(args.duration)]
    flags = [("--gust-on", args.gust_on), ("--lockstep", args.lockstep), ("--no-rt", args.no_rt)]
    return argv + [flag for flag, on in flags if on]


def _run_c(args: argparse.Namespace) -> int:
    """Build sewt-vwt for the configuration if needed, then become it (exec): the process
    that answers the control port and that a test may kill is the C tunnel itself."""
    import os
    import sys

    from sewt.host.c_vwt import ensure_vwt
    from sewt.host.wing import load_wing

    if args.wing is not None:
        raise UserError(f"--wing {args.wing}: the C tunnel runs the wing it was generated for "
                        "(the shipped one); use --engine python for another wing")
    exe = ensure_vwt(config_of(args))
    amp = load_wing().gust_amplitude_m_s if args.gust_amp is None else args.gust_amp
    sys.stdout.flush()
    os.execv(str(exe), [str(exe), *_c_args(args, amp)])
    return 1  # not reached


def _run_python(args: argparse.Namespace) -> int:
    from sewt.host.vwt import Gust, VirtualWindTunnel
    from sewt.host.wing import load_wing

    wing = load_wing(args.wing)
    amp = wing.gust_amplitude_m_s if args.gust_amp is None else args.gust_amp
    vwt = VirtualWindTunnel(wing, config_of(args), args.can, args.pwm_port, args.control_port,
                            Gust(args.gust_hz, amp, args.gust_on), args.pwm_failsafe_ms)
    signal.signal(signal.SIGTERM, lambda *_: setattr(vwt, "running", False))
    print(f"vwt ready: DAQ to {args.can} at 3000 Hz, PWM on 127.0.0.1:{vwt.pwm_port}, "
          f"control on 127.0.0.1:{vwt.control_port}", flush=True)
    try:
        vwt.run(args.duration)
    except KeyboardInterrupt:
        pass
    finally:
        vwt.close()
    print(f"vwt stopped: {vwt.status()}", flush=True)
    return 0 if vwt.counters.samples else 1
