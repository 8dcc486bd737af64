"""sewt load [--build-dir DIR] [--xcp-port P] [--xcp-transport udp|tcp] [--can SPEC]
[--pwm SPEC] [--remote DEST] ...

Deploys the built target: a fresh seed & key secret (DIR/xcp.key), sewt-target started with
`--xcp` and `--key`, the definition hash it reports checked against DIR/gen/manifest.json,
one XCP read to prove the link, the session written to DIR/target.json with the session
A2L DIR/target.a2l (the build's A2L with the endpoint this target serves: the file a
master opens), and the supervising agent (`sewt supervise`) started in the background
unless --no-supervise.

The key of a running target is never replaced: a target that answers on the XCP port (or,
with --remote, whose process is alive over ssh) makes `load` refuse unless --restart, which
stops it first.
"""

from __future__ import annotations

import argparse
import contextlib
import re
import secrets
import shlex
import subprocess
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

from sewt import atomic
from sewt.errors import UserError
from sewt.host.commands._common import add_build_dir
from sewt.host.link import (
    KEY,
    Session,
    agent_path,
    connect,
    manifest_hash,
    read,
    stop_local,
)
from sewt.host.supervising import AGENT_SOCKET, AgentError, agent_alive, ask
from sewt.host.xcp_client import hello

SESSION_A2L = "target.a2l"  # GET_ID type 1 answers its name (target_c/host_link.c)
READY = re.compile(r"sewt-target: ready \(.*xcp (\d+), definition ([0-9a-f]{64})\)")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "load", help="deploy and start sewt-target with the XCP host link",
        description="Start DIR/sewt-target with --xcp and a fresh key (DIR/xcp.key), locally or "
        "on a remote Linux machine over ssh/scp (--remote USER@HOST), check that the "
        "definition hash the target reports is DIR/gen/manifest.json's, and write the session "
        "DIR/target.json that the other verbs use. --stop quits the loaded target.",
    )
    add_build_dir(p, output=True)
    p.add_argument("--xcp-port", type=int, default=5555, help="XCP UDP port (default 5555)")
    p.add_argument("--xcp-transport", choices=("udp", "tcp"), default="udp",
                   help="XCP on UDP (default) or on TCP; recorded in the session, so every "
                   "verb uses it (the same seed & key and authentication on both)")
    p.add_argument("--can", default="udp:127.0.0.1:20000",
                   help="DAQ input of the target (default udp:127.0.0.1:20000)")
    p.add_argument("--pwm", default="sysfs",
                   help="servo output: sysfs[:ROOT] or udp:HOST:PORT "
                   "(the vwt: udp:127.0.0.1:20010)")
    p.add_argument("--cmd-port", type=int, default=20001,
                   help="the target's local text port (status, quit; default 20001)")
    p.add_argument("--link-timeout-ms", type=int, default=500,
                   help="host link loss while armed → HOST_LINK fault (default 500)")
    p.add_argument("--overrun-limit", type=int, help="target's --overrun-limit (default 5)")
    p.add_argument("--max-step-gap-ms", type=float,
                   help="target's --max-step-gap-ms (default 3 periods)")
    p.add_argument("--watchdog-ms", type=int, help="target's --watchdog-ms (default 20)")
    p.add_argument("--no-rt", action="store_true", help="target without mlockall/SCHED_FIFO")
    p.add_argument("--remote", metavar="USER@HOST", default="",
                   help="deploy over ssh/scp to this machine instead of locally")
    p.add_argument("--remote-dir", default="/tmp/sewt", help="remote folder (default /tmp/sewt)")
    p.add_argument("--restart", action="store_true", help="stop a target already loaded first")
    p.add_argument("--stop", action="store_true", help="quit the loaded target and exit")
    p.add_argument("--no-supervise", action="store_true",
                   help="do not start the supervising agent (sewt supervise); without a "
                   "supervising session the target does not arm")
    p.set_defaults(func=run)


def _target_args(args: argparse.Namespace, exe: str, key: str) -> list[str]:
    where = f"0.0.0.0:{args.xcp_port}" if args.remote else f"127.0.0.1:{args.xcp_port}"
    transport = getattr(args, "xcp_transport", "udp")
    cmd = [exe, "--can", args.can, "--pwm", args.pwm, "--cmd", f"127.0.0.1:{args.cmd_port}",
           "--xcp", f"tcp:{where}" if transport == "tcp" else where,
           "--key", key, "--link-timeout-ms", str(args.link_timeout_ms)]
    if args.overrun_limit is not None:
        cmd += ["--overrun-limit", str(args.overrun_limit)]
    for flag, value in (("--max-step-gap-ms", args.max_step_gap_ms),
                        ("--watchdog-ms", args.watchdog_ms)):
        cmd += [flag, str(value)] if value is not None else []
    return cmd + (["--no-rt"] if args.no_rt else [])


def _fresh_key(path: Path) -> None:
    """32 random bytes, hex; the file is 0600 from its creation (then renamed into place)."""
    atomic.write_text(path, secrets.token_hex(32) + "\n", mode=0o600)


def _wait_ready(read_log: object, timeout_s: float = 10.0) -> tuple[int, str]:
    assert callable(read_log)
    end = time.monotonic() + timeout_s
    text = ""
    while time.monotonic() < end:
        text = str(read_log())
        m = READY.search(text)
        if m:
            return int(m.group(1)), m.group(2)
        if "sewt-target: " in text and "sewt-target: ready" not in text and "warning" not in text:
            break  # an initialization error: the first line says why
        time.sleep(0.1)
    last = (text.strip().splitlines() or ["no output"])[-1]
    raise UserError(f"sewt-target did not start: {last}")


def _start_local(args: argparse.Namespace, root: Path) -> Session:
    exe, key, log = root / "sewt-target", root / KEY, root / "sewt-target.log"
    if not exe.is_file() or not (root / "sewt-target.a2l").is_file():
        raise UserError(f"{exe} or its A2L missing (run 'sewt build --build-dir {root}')")
    _fresh_key(key)
    with log.open("w") as out:
        proc = subprocess.Popen(_target_args(args, str(exe.resolve()), str(key.resolve())),
                                stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True)  # outlives this command
    try:
        port, definition = _wait_ready(log.read_text)
    except UserError:
        proc.kill()
        raise
    return Session("127.0.0.1", port, args.cmd_port, str((root / "sewt-target.a2l").resolve()),
                   str(key.resolve()), str(exe.resolve()), definition, pid=proc.pid,
                   log=str(log.resolve()))


def _remote(argv: list[str], what: str, timeout_s: float) -> subprocess.CompletedProcess[str]:
    """ssh/scp with a timeout that ends in one line, not a traceback."""
    try:
        return subprocess.run(argv, capture_output=True, text=True, check=False,
                              timeout=timeout_s)
    except subprocess.TimeoutExpired:
        raise UserError(f"{what}: no answer within {timeout_s:g} s (stopped)") from None


def _ssh(dest: str, command: str) -> str:
    res = _remote(["ssh", "-o", "BatchMode=yes", dest, command], f"ssh {dest}", 30)
    if res.returncode != 0:
        raise UserError(f"ssh {dest}: {(res.stderr.strip().splitlines() or ['failed'])[-1]}")
    return res.stdout


def _start_remote(args: argparse.Namespace, root: Path) -> Session:
    """Copy binary, manifest and key; start it detached; read its ready line."""
    dest, rdir = args.remote, args.remote_dir
    key = root / KEY
    _fresh_key(key)
    _ssh(dest, f"mkdir -p {shlex.quote(rdir)} && chmod 700 {shlex.quote(rdir)}")
    files = [str(root / "sewt-target"), str(root / "gen" / "manifest.json"), str(key)]
    res = _remote(["scp", "-q", "-o", "BatchMode=yes", *files, f"{dest}:{rdir}/"],
                  f"scp to {dest}", 120)
    if res.returncode != 0:
        raise UserError(f"scp to {dest}: {(res.stderr.strip().splitlines() or ['failed'])[-1]}")
    cmd = " ".join(shlex.quote(a) for a in _target_args(args, "./sewt-target", f"./{KEY}"))
    pid = _ssh(dest, f"cd {shlex.quote(rdir)} && chmod 600 {KEY} && (nohup {cmd} "
                     "> sewt-target.log 2>&1 < /dev/null & echo $! > sewt-target.pid; "
                     "cat sewt-target.pid)").strip()
    port, definition = _wait_ready(
        lambda: _ssh(dest, f"cat {shlex.quote(rdir)}/sewt-target.log"), timeout_s=20.0)
    host = dest.split("@")[-1]
    return Session(host, port, 0, str((root / "sewt-target.a2l").resolve()), str(key.resolve()),
                   str((root / "sewt-target").resolve()), definition,
                   pid=int(pid) if pid.isdigit() else 0, remote=dest, remote_dir=rdir)


def _remote_running(dest: str, rdir: str) -> bool:
    """Over ssh: is the process in DEST:RDIR/sewt-target.pid alive?"""
    q = shlex.quote(rdir)
    out = _ssh(dest, f"if [ -f {q}/sewt-target.pid ] && kill -0 \"$(cat {q}/sewt-target.pid)\" "
                     "2>/dev/null; then echo running; else echo none; fi")
    return out.strip() == "running"


def _running_target(args: argparse.Namespace, old: Session | None) -> str:
    """What shows that a target runs (and holds the current key), or ''."""
    if old is not None and old.local_alive():
        return f"pid {old.pid}"
    if args.remote and _remote_running(args.remote, args.remote_dir):
        return f"a sewt-target process on {args.remote}"
    host = args.remote.split("@")[-1] if args.remote else "127.0.0.1"
    ports = {(host, args.xcp_port)}
    if old is not None:
        ports.add((old.host, old.xcp_port))
    for h, port in sorted(ports):
        for transport in ("udp", "tcp"):  # either transport holds the key in use
            if hello(h, port, timeout_s=0.5, transport=transport) is not None:
                return f"a target answering XCP on {h}:{port}"
    return ""


def _stop_agent(session: Session | None) -> None:
    path = agent_path(session) if session is not None else None
    if path is None:
        return
    with contextlib.suppress(AgentError):
        ask(path, {"op": "quit"})
    end = time.monotonic() + 5.0
    while agent_alive(path) and time.monotonic() < end:
        time.sleep(0.05)


def _stop(old: Session | None) -> None:
    if old is not None:
        _stop_agent(old)  # it disarms an armed target before it lets go
    if old is not None and old.remote and old.pid > 0:
        # SIGTERM: the target writes the flaps neutral and exits
        _ssh(old.remote, f"kill {old.pid}")
    elif old is None or not stop_local(old):
        raise UserError("no target loaded to stop")


def _start_agent(root: Path) -> tuple[int, Path]:
    """`sewt supervise` in the background; returns once its local API answers."""
    path = (root / AGENT_SOCKET).resolve()
    log = root / "supervise.log"
    with log.open("w") as out:
        proc = subprocess.Popen([sys.executable, "-m", "sewt.host.commands.supervise",
                                 "--build-dir", str(root)], stdout=out, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, start_new_session=True)
    end = time.monotonic() + 60.0  # a loaded machine takes seconds to import Python
    while time.monotonic() < end:
        if agent_alive(path):
            return proc.pid, path
        if proc.poll() is not None:
            break
        time.sleep(0.1)
    if proc.poll() is None:
        proc.kill()
    last = (log.read_text().strip().splitlines() or ["no output"])[-1]
    raise UserError(f"the supervising agent did not start: {last}")


def _session_protocol(session: Session) -> str:
    """UDP, or TCP if the session says so (an XCP-on-TCP load records it in target.json)."""
    for key in ("xcp_protocol", "xcp_transport", "transport", "protocol"):
        value = str(getattr(session, key, "") or "")
        if value:
            return "TCP" if "tcp" in value.lower() else "UDP"
    return "UDP"


def _session_a2l(root: Path, session: Session) -> Path:
    """DIR/target.a2l: the build's A2L with the host, port and transport served now."""
    from sewt.codegen.a2l import XcpEndpoint, with_endpoint

    built = Path(session.a2l)
    endpoint = XcpEndpoint(host=session.host, port=session.xcp_port,
                           protocol=_session_protocol(session))
    path = root / SESSION_A2L
    atomic.write_text(path, with_endpoint(built.read_text(encoding="ascii"), endpoint), "ascii")
    return path.resolve()


def _check_a2l(root: Path) -> None:
    """Refuse before anything starts if the build's A2L cannot become a session A2L."""
    from sewt.codegen.a2l import XcpEndpoint, with_endpoint

    built = root / "sewt-target.a2l"
    if built.is_file():
        with_endpoint(built.read_text(encoding="ascii", errors="replace"), XcpEndpoint())


def run(args: argparse.Namespace) -> int:
    root: Path = args.build_dir
    old = None
    try:
        old = Session.load(root)
    except UserError:
        pass
    if args.stop:
        _stop(old)
        assert old is not None
        print(f"stopped sewt-target (pid {old.pid}{' on ' + old.remote if old.remote else ''})")
        return 0
    running = _running_target(args, old)
    if running and not args.restart:
        raise UserError(f"a target is running already ({running}); its key stays: use "
                        "--restart or 'sewt load --stop'")
    if running:
        _stop(old)
        end = time.monotonic() + 5.0
        while (still := _running_target(args, None)) and time.monotonic() < end:
            time.sleep(0.1)
        if still:
            raise UserError(f"--restart: {still} still; stop it first (its key stays)")
    _stop_agent(old)  # an agent left from a target that died holds the old key
    expected = manifest_hash(root)
    _check_a2l(root)
    session = _start_remote(args, root) if args.remote else _start_local(args, root)
    session.started = datetime.now(UTC).isoformat(timespec="seconds")
    session.xcp_transport = args.xcp_transport
    if session.definition_sha256 != expected:
        stop_local(session)
        raise UserError(f"target reports definition {session.definition_sha256[:12]}…, "
                        f"{root}/gen/manifest.json says {expected[:12]}…: rebuild and load again")
    session.a2l = str(_session_a2l(root, session))
    with connect(session) as xcp:
        step = int(read(xcp, "tm.step_counter"))
    path = session.save(root)
    print(f"loaded: sewt-target pid {session.pid} on {session.host}, "
          f"XCP {session.xcp_transport.upper()} "
          f"{session.host}:{session.xcp_port}, definition {expected[:12]}… matches, step {step}; "
          f"session {path}")
    print(f"A2L for an XCP master: {session.a2l} (XCP_ON_{_session_protocol(session)}_IP "
          f"{session.host}:{session.xcp_port})")
    if not args.no_supervise:
        pid, sock = _start_agent(root)
        print(f"supervising: agent pid {pid}, local API {sock} (the one-shot verbs use it)")
    return 0
