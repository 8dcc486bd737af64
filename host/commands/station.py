"""sewt station [--port 8080] [--session build/target.json] [--bind ADDRESS] [--key FILE]

The operator station in the browser: holds the one XCP link to the loaded target as the
supervising session (what `sewt supervise` does, sharing its code, host/supervising.py),
serves the one-shot verbs on the same local API (DIR/agent.sock) and a single page at
http://127.0.0.1:PORT — primary flight display, strip charts, supervisor panel, stick,
calibration, recordings and scenarios (docs/station.md). A `sewt supervise` agent already
running (`sewt load` starts one) hands over to the station. On exit (Ctrl-C, SIGTERM) an
armed target is disarmed first.
"""

from __future__ import annotations

import argparse
import ipaddress
import secrets
import sys
from pathlib import Path

from sewt.errors import UserError
from sewt.paths import DEFAULT_BUILD


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("station", help="the operator station in the browser (flight display, "
                       "plots, arming, calibration); the supervising session",
                       description=__doc__.split("\n\n", 1)[1],
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--port", type=int, default=8080, help="HTTP port (default 8080; 0: any "
                   "free port, printed at start)")
    p.add_argument("--session", type=Path, default=DEFAULT_BUILD / "target.json",
                   metavar="FILE", help="the session 'sewt load' wrote "
                   f"(default {DEFAULT_BUILD / 'target.json'})")
    p.add_argument("--bind", metavar="ADDRESS", help="serve the lab network on ADDRESS "
                   "instead of 127.0.0.1 only; every control action then needs the token "
                   "printed at start (viewers without it are read-only)")
    p.add_argument("--key", type=Path, metavar="FILE",
                   help="seed & key secret (default: the session's DIR/xcp.key)")
    p.add_argument("--vwt", default="127.0.0.1:20011", metavar="HOST:PORT",
                   help="the virtual wind tunnel's control port, for scenario 3's gust "
                   "(default 127.0.0.1:20011)")
    p.set_defaults(func=run)


def _check_bind(address: str) -> str:
    try:
        ipaddress.ip_address(address)
    except ValueError:
        raise UserError(f"--bind {address!r}: not an IP address (e.g. 0.0.0.0, 192.168.1.10)"
                        ) from None
    return address


def run(args: argparse.Namespace) -> int:
    from sewt.host.station.app import serve_station

    if not 0 <= args.port <= 65535:
        raise UserError(f"--port {args.port}: expected 0..65535")
    if args.session.name != "target.json":
        raise UserError(f"--session {args.session}: expected a target.json written by "
                        "'sewt load'")
    address = _check_bind(args.bind) if args.bind else "127.0.0.1"
    token = secrets.token_urlsafe(18)
    serve_station(args.session.parent, address, args.port, token,
                  embed_token=args.bind is None, key_file=args.key, vwt=args.vwt)
    print("station: session ended", flush=True)
    return 0


def main(argv: list[str] | None = None) -> int:
    """`python -m sewt.host.commands.station`: the verb without importing every other verb
    (seconds on a loaded machine)."""
    p = argparse.ArgumentParser(prog="sewt station")
    sub = p.add_subparsers(dest="verb", required=True)
    register(sub)
    args = p.parse_args(["station", *(argv if argv is not None else sys.argv[1:])])
    try:
        return int(args.func(args) or 0)
    except UserError as exc:
        print(f"sewt station: {exc}", flush=True)
        return exc.exit_code


if __name__ == "__main__":
    raise SystemExit(main())
