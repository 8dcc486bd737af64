"""sewt supervise [--build-dir DIR] [--key FILE]

The supervising agent: holds the one XCP link to the loaded target (DIR/target.json),
unlocked, with the authenticated heartbeat that the target needs to arm and whose loss
while armed is the HOST_LINK fault; serves the one-shot verbs (arm, disarm, ack, ctrl,
gla, stick, set, get, status) on DIR/agent.sock (AF_UNIX, 0600). `sewt load` starts it in
the background; run it by hand after `sewt load --no-supervise`. On exit (SIGTERM, Ctrl-C,
`sewt load --stop`) it disarms an armed target first, then ends the session.
"""

from __future__ import annotations

import argparse
import signal
from pathlib import Path
from types import FrameType

from sewt.host.commands._common import add_build_dir
from sewt.host.link import Session, key_of
from sewt.host.supervising import AGENT_SOCKET, SupervisingSession, agent_alive, serve


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("supervise", help="hold the XCP link as the supervising session "
                       "(heartbeat) and serve the one-shot verbs (started by 'sewt load')")
    _options(p)


def _options(p: argparse.ArgumentParser) -> None:
    add_build_dir(p)
    p.add_argument("--key", type=Path, metavar="FILE",
                   help="seed & key secret (default: the session's DIR/xcp.key)")
    p.set_defaults(func=run)


def _interrupt(signum: int, frame: FrameType | None) -> None:
    del signum, frame
    raise KeyboardInterrupt


def run(args: argparse.Namespace) -> int:
    root: Path = args.build_dir
    session = Session.load(root)
    path = (root / AGENT_SOCKET).resolve()
    if agent_alive(path):
        print(f"supervise: an agent already serves {path}")
        return 0
    sup = SupervisingSession(session.a2l_model(), key_of(session, args.key))
    sup.open()
    session.agent_socket = str(path)
    session.save(root)
    signal.signal(signal.SIGTERM, _interrupt)
    print(f"supervising: {session.host}:{session.xcp_port}, local API {path}", flush=True)
    try:
        serve(path, sup)
    except KeyboardInterrupt:
        pass
    print("supervise: session ended", flush=True)
    return 0


def main(argv: list[str] | None = None) -> int:
    """`python -m sewt.host.commands.supervise`: what `sewt load` starts; it skips the
    import of every other verb (seconds on a loaded machine)."""
    from sewt.errors import UserError

    p = argparse.ArgumentParser(prog="sewt supervise")
    _options(p)
    try:
        return run(p.parse_args(argv))
    except UserError as exc:
        print(f"sewt supervise: {exc}", flush=True)
        return exc.exit_code


if __name__ == "__main__":
    raise SystemExit(main())
