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
        "'gust on', 'gust off', 'gust hz X', 'gust amp X', 'status', 'quit'.",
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
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from sewt.host.vwt import Gust, VirtualWindTunnel, _positive
    from sewt.host.wing import load_wing

    # the same rule as the control port's 'gust hz X' / 'gust amp X', before any work
    for flag, value, zero in (("--gust-hz", args.gust_hz, False),
                              ("--gust-amp", args.gust_amp, True)):
        try:
            if value is not None:
                _positive(repr(value), allow_zero=zero)
        except ValueError as exc:
            raise UserError(f"{flag}: {exc}") from None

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


