"""Which target, which A2L, which key: the session that `sewt load` writes.

`sewt load` starts sewt-target with `--xcp` (locally, or on a remote Linux machine over SSH)
and writes DIR/target.json; every other operator verb reads it and talks XCP to that target
with the A2L and key named there. The XCP slave serves one master at a time. `sewt load`
also starts the supervising agent (`sewt supervise`, host/supervising.py), which holds
that one link: every verb goes through its local socket (DAQ streamed by the agent for
`monitor`, `record`, `scenario run`). With `--key FILE`, or without an agent, a verb
connects directly; `fly` and `scenario run` then supervise the target themselves, a
one-shot verb does not: the target will not arm for it.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import socket
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TypeVar

from sewt import atomic
from sewt.errors import UserError
from sewt.host.supervisor_codes import FAULTS, STATES
from sewt.host.xcp_client import A2l, XcpClient, XcpClientError, XcpTargetError, read_secret

T = TypeVar("T")
SESSION = "target.json"
KEY = "xcp.key"
ERR_ACCESS_LOCKED = 0x25
DEG = math.pi / 180.0


class Session:
    """What `load` deployed. Paths are host paths; `remote` is an ssh destination or '';
    `agent_socket` the supervising agent's local socket ('' = none started);
    `xcp_transport` "tcp" after `load --xcp-transport tcp` (every verb follows it).

    A plain class, not a dataclass: `dataclasses` imports `inspect` (a few ms), which every
    one-shot verb would pay (issue 14). FIELDS is the order of the session file's keys."""

    FIELDS = ("host", "xcp_port", "cmd_port", "a2l", "key", "exe", "definition_sha256", "pid",
              "remote", "remote_dir", "log", "started", "agent_socket", "xcp_transport")

    def __init__(self, host: str, xcp_port: int, cmd_port: int, a2l: str, key: str, exe: str,
                 definition_sha256: str, pid: int = 0, remote: str = "", remote_dir: str = "",
                 log: str = "", started: str = "", agent_socket: str = "",
                 xcp_transport: str = "udp") -> None:
        self.host, self.xcp_port, self.cmd_port = host, xcp_port, cmd_port
        self.a2l, self.key, self.exe = a2l, key, exe
        self.definition_sha256, self.pid = definition_sha256, pid
        self.remote, self.remote_dir, self.log, self.started = remote, remote_dir, log, started
        self.agent_socket, self.xcp_transport = agent_socket, xcp_transport

    def as_dict(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in self.FIELDS}

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Session) and self.as_dict() == other.as_dict()

    __hash__ = None  # type: ignore[assignment]  # mutable, as the dataclass was

    def __repr__(self) -> str:
        return "Session(" + ", ".join(f"{k}={v!r}" for k, v in self.as_dict().items()) + ")"

    def save(self, build_dir: Path) -> Path:
        path = build_dir / SESSION
        atomic.write_text(path, json.dumps(self.as_dict(), indent=2) + "\n")
        return path

    @classmethod
    def load(cls, build_dir: Path) -> Session:
        path = build_dir / SESSION
        if not path.is_file():
            raise UserError(f"{path}: no target loaded (run 'sewt load' first)")
        try:
            return cls(**json.loads(path.read_text()))
        except (json.JSONDecodeError, TypeError) as exc:
            raise UserError(f"{path}: not a sewt session file ({exc})") from None

    def a2l_model(self) -> A2l:
        a2l = A2l.load(self.a2l)
        a2l.host, a2l.port, a2l.transport = self.host, self.xcp_port, self.xcp_transport
        return a2l

    def local_alive(self) -> bool:
        if self.remote or self.pid <= 0:
            return False
        try:
            os.kill(self.pid, 0)
        except OSError:
            return False
        # a zombie of ours or a recycled pid: the command port must answer too
        return command_port(self, "status", 1.0) is not None


def agent_path(session: Session) -> Path | None:
    return Path(session.agent_socket) if session.agent_socket else None


def key_of(session: Session, key_file: Path | None = None) -> bytes:
    path = Path(key_file or session.key)
    if not path.is_file():
        raise UserError(f"{path}: key file missing (it is written by 'sewt load')")
    try:
        return read_secret(path)
    except ValueError:
        raise UserError(f"{path}: not a hex key file") from None


@contextmanager
def connect(session: Session, unlock: bool = False, key_file: Path | None = None,
            timeout_s: float = 2.0, supervise: bool = True) -> Iterator[XcpClient]:
    """An XCP session with the target; `unlock` runs seed & key (and then, with
    `supervise`, this session supervises the target: authenticated heartbeats).

    With a supervising agent running (and no other key given) every verb uses the agent's
    session: its heartbeat comes from the agent's process, so a busy verb (a recording
    converted with numpy holds the GIL for a while) cannot starve it. With `--key`, or
    without an agent, the verb connects directly (a running agent hands its link over for
    the duration, refused while the target is armed)."""
    from sewt.host.supervising import AgentClient, handed_over

    agent = agent_path(session)
    if key_file is None and agent is not None:
        # one connection for the ping and the verb; the A2L parsed only if the verb needs it
        via = AgentClient(agent, session.a2l_model)
        try:
            if via.alive():
                yield via  # type: ignore[misc]
                return
        finally:
            via.close()
    with handed_over(agent) if agent is not None else contextlib.nullcontext():
        with _direct(session, unlock, key_file, timeout_s, supervise) as client:
            yield client


@contextmanager
def _direct(session: Session, unlock: bool, key_file: Path | None, timeout_s: float,
            supervise: bool) -> Iterator[XcpClient]:
    # DAQ needs the DAQ resource unlocked: the session's key comes along whenever it exists
    keyed = unlock or key_file is not None or Path(session.key).is_file()
    secret = key_of(session, key_file) if keyed else None
    client = XcpClient(session.a2l_model(), secret, timeout_s=timeout_s, supervise=supervise)
    quiet_pyxcp()
    try:
        client.__enter__()
    except Exception as exc:  # pyxcp raises its own types for a silent slave
        client.master.close()
        first = (str(exc).splitlines() or [type(exc).__name__])[0]
        raise UserError(f"no XCP answer from {session.host}:{session.xcp_port} ({first}); is "
                        "the target running, or another master (monitor, record) connected?"
                        ) from None
    try:
        if unlock:
            try:
                client.unlock()
            except XcpTargetError as exc:
                if exc.code == ERR_ACCESS_LOCKED:
                    raise UserError("unlock refused: wrong key (calibration stays locked)"
                                    ) from None
                raise UserError(f"unlock failed: {exc}") from None
        yield client
    finally:
        settle(client)
        client.close()


def settle(client: XcpClient, steps: int = 2, timeout_s: float = 0.5) -> None:
    """Before a supervising session ends: let the target commit and act on its last writes
    (a disarm committed in the step its supervisor also sees the session end would be
    judged armed and unsupervised: HOST_LINK). Waits `steps` target steps."""
    if not client.keyed or "tm.step_counter" not in client.a2l.signals:
        return
    with contextlib.suppress(Exception):
        start = client.read("tm.step_counter")
        end = time.monotonic() + timeout_s
        while client.read("tm.step_counter") < start + steps and time.monotonic() < end:
            time.sleep(0.001)


def quiet_pyxcp() -> None:
    """pyxcp logs a refused UDP port (no target) as a page of rich traceback; the verbs say
    it in one line instead."""
    import logging

    for name in ("pyxcp", "pyxcp.transport"):
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)


def command_port(session: Session, text: str, timeout_s: float = 2.0) -> str | None:
    """One command on the target's text port (local targets: status, quit)."""
    if session.remote or not session.cmd_port:
        return None
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.settimeout(timeout_s)
        try:
            sock.sendto(text.encode(), ("127.0.0.1", session.cmd_port))
            return sock.recv(4096).decode()
        except OSError:
            return None


def parse_status(line: str) -> dict[str, str]:
    return dict(w.split("=", 1) for w in line.split() if "=" in w)


def arm_refusal(status: dict[str, str]) -> str:
    """Why the target refused to arm, from its status line (`reject`), and what to do when
    the DAQ is stale because it comes from a source the target does not take: it keeps the
    DAQ peer it first heard (docs/supervisor.md, DAQ peer filter), so a tunnel restarted under a
    running target feeds it nothing."""
    why = status.get("reject", "?").replace("_", " ")
    foreign = status.get("can_foreign", "0")
    if why == "DAQ not fresh" and foreign.isdigit() and int(foreign) > 0:
        why += (f" ({foreign} DAQ datagrams from a source other than the target's DAQ peer: "
                "a restarted tunnel needs 'sewt load --restart')")
    return why


def fault_names(bits: int) -> str:
    names = [n for i, n in enumerate(FAULTS) if bits & (1 << i)]
    return "|".join(names) or "none"


def state_name(value: float) -> str:
    k = int(value)
    return STATES[k] if 0 <= k < len(STATES) else f"?{k}"


def _xcp_timeout(exc: BaseException) -> bool:
    """A pyxcp response timeout. Without importing pyxcp: its package imports asammdf
    (seconds), and a one-shot verb served by the agent never loads it — if pyxcp is not
    loaded, the exception cannot be its timeout."""
    types = sys.modules.get("pyxcp.types")
    return types is not None and isinstance(exc, types.XcpTimeoutError)


def retry(fn: Callable[..., T], *args: Any, attempts: int = 3) -> T:
    """Run an idempotent XCP exchange again when its response timed out. On a loaded host a
    response can be lost (UDP) or the target's sender starved; writes here carry absolute
    values (a request counter is written as read + 1), so repeating one is harmless."""
    for k in range(attempts):
        try:
            return fn(*args)
        except Exception as exc:
            if not _xcp_timeout(exc):
                raise
            if k == attempts - 1:
                raise UserError(f"the target stopped answering ({attempts} timeouts)") from None
    raise AssertionError("unreachable")


def read(client: XcpClient, name: str) -> float:
    """A measurement or characteristic read with a one-line error for the user."""
    try:
        return retry(client.read, name)
    except XcpTargetError as exc:
        raise UserError(f"the target refused to read {name}: {exc}") from None


def write(client: XcpClient, name: str, value: float) -> None:
    """A characteristic write with a one-line error for the user."""
    try:
        retry(client.write, name, value)
    except XcpClientError as exc:
        raise UserError(str(exc)) from None
    except XcpTargetError as exc:
        raise UserError(f"the target refused {name} = {value!r}: {exc}") from None


def bump(client: XcpClient, counter: str) -> None:
    """One request: the host increments the target's request counter."""
    write(client, counter, read(client, counter) + 1.0)


def read_many(client: XcpClient, names: list[str]) -> dict[str, float]:
    """Several values in one exchange with the agent, or in as few SHORT_UPLOADs as the
    addresses allow on a direct link (XcpClient.read_many); a refused read is one line."""
    try:
        return retry(client.read_many, names)
    except XcpTargetError as exc:
        raise UserError(f"the target refused to read {', '.join(names)}: {exc}") from None


def wait_state(client: XcpClient, want: set[str], timeout_s: float = 1.0) -> str:
    """The supervisor's state once it is in `want` (or when the time is up)."""
    end = time.monotonic() + timeout_s
    state = state_name(read(client, "tm.state"))
    while state not in want and time.monotonic() < end:
        time.sleep(0.01)
        state = state_name(read(client, "tm.state"))
    return state


def stop_local(session: Session, timeout_s: float = 5.0) -> bool:
    """Quit a local target (flaps to neutral); SIGTERM if it does not answer."""
    if session.remote or session.pid <= 0:
        return False
    command_port(session, "quit", 1.0)
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if not _pid_running(session.pid):
            return True
        time.sleep(0.05)
    import signal

    try:
        os.kill(session.pid, signal.SIGTERM)
    except OSError:
        return True
    return True


def _pid_running(pid: int) -> bool:
    try:
        done, _ = os.waitpid(pid, os.WNOHANG)
        if done == pid:
            return False
    except ChildProcessError:
        pass
    try:
        os.kill(pid, 0)
    except OSError:
        return False
    # a zombie (parent has not reaped it) no longer runs
    try:
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


def manifest_hash(build_dir: Path) -> str:
    path = build_dir / "gen" / "manifest.json"
    if not path.is_file():
        raise UserError(f"{path}: missing (run 'sewt build' first)")
    doc: dict[str, Any] = json.loads(path.read_text())
    return str(doc.get("definition_sha256", ""))
