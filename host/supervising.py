"""The supervising session: the one XCP link to the target, held for the operator.

The target arms only while a supervising session exists (a keyed master whose
authenticated heartbeat is fresh, docs/xcp.md). `SupervisingSession` is that session: an
unlocked `XcpClient` (its heartbeat thread runs inside) with serialized access, and the
ability to hand the link to a long-running verb (`record`, `monitor`, `scenario`) while the
target is disarmed and to take it back. `sewt supervise` serves it to the one-shot verbs
over a local socket (`AgentServer`, AF_UNIX in the build folder, 0600); the operator
station serves the same session to its web page.

The local API is one JSON object per line each way:
    {"op": "ping"} | {"op": "read", "name": N} | {"op": "read_many", "names": [...]}
    | {"op": "write", "name": N, "value": V}
    | {"op": "write_unchecked", ...} | {"op": "locked"} | {"op": "yield", "pid": P}
    | {"op": "resume"} | {"op": "quit"} | {"op": "daq", "names": [...]}
→ {"ok": true, ...} or {"ok": false, "error": "target"|"client"|"agent", ...}.
A verb may send several requests on one connection (`AgentClient` does: one connection,
one handler thread in the agent, for the whole verb); "read_many" answers {"values":
{name: value}} from as few SHORT_UPLOADs as the addresses allow (`sewt status`).
After a "daq" answer ({"ok": true, "header": [...]}) the connection carries the samples,
binary: frames of `n_rows:u32 n_cols:u32`, n_rows timestamps (u64), n_rows × n_cols
float64 (little-endian), every DAQ_FORWARD_S, until the verb closes the connection or
sends a line (then the DAQ list stops). `record`, `monitor` thus run through the agent,
also while the target is armed.
"""

from __future__ import annotations

import array
import contextlib
import json
import os
import select
import socket
import socketserver
import struct
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from sewt.errors import UserError
from sewt.host.xcp_client import A2l, DaqStream, XcpClient, XcpClientError, XcpTargetError

AGENT_SOCKET = "agent.sock"
ARMED_STATES = {2.0, 3.0}  # ARMED, ACTIVE (host/link.STATES)
RECONNECT_S = 0.25
DAQ_FORWARD_S = 0.02
FRAME = struct.Struct("<II")


class SupervisingSession:
    """One keyed, supervising XCP session; thread-safe; survives hand-overs."""

    def __init__(self, a2l: A2l, secret: bytes, timeout_s: float = 2.0) -> None:
        self.a2l = a2l
        self.secret = secret
        self.timeout_s = timeout_s
        self._client: XcpClient | None = None
        self._lock = threading.RLock()
        self.yielded_to = 0  # pid holding the link instead of us, 0 = none
        self._resume = threading.Event()
        self._daq = threading.Lock()

    # -- the link ----------------------------------------------------------------------------

    def open(self, preempt: str = "unkeyed") -> None:
        """Connect (pre-empting as allowed), unlock, start the heartbeat."""
        from sewt.host.link import quiet_pyxcp

        quiet_pyxcp()
        client = XcpClient(self.a2l, self.secret, timeout_s=self.timeout_s, preempt=preempt)
        try:
            client.__enter__()
        except Exception as exc:
            client.master.close()
            first = (str(exc).splitlines() or [type(exc).__name__])[0]
            raise UserError(f"no XCP answer from {self.a2l.host}:{self.a2l.port} ({first})"
                            ) from None
        try:
            client.unlock()
        except XcpTargetError as exc:
            client.close()
            raise UserError(f"unlock refused: {exc}") from None
        with self._lock:
            self._client = client

    def close(self, disarm: bool = True) -> None:
        """End the session; first disarm an armed target, so leaving is not a fault."""
        from sewt.host.link import settle

        with self._lock:
            client, self._client = self._client, None
        if client is None:
            return
        with contextlib.suppress(Exception):
            if disarm and client.read("tm.state") in ARMED_STATES:
                client.write("cmd_disarm_count", client.read("cmd_disarm_count") + 1.0)
                end = time.monotonic() + 1.0
                while client.read("tm.state") in ARMED_STATES and time.monotonic() < end:
                    time.sleep(0.01)
        settle(client)
        client.close()

    @property
    def client(self) -> XcpClient:
        """The link; while it is being taken back after a hand-over, wait for it a little."""
        end = time.monotonic() + 5.0
        while True:
            with self._lock:
                if self._client is not None:
                    return self._client
            returning = (not self.yielded_to or self._resume.is_set()
                         or not _pid_alive(self.yielded_to))
            if not returning or time.monotonic() > end:
                why = f"yielded to pid {self.yielded_to}" if self.yielded_to else "not connected"
                raise UserError(f"the supervising session has no link ({why})")
            time.sleep(0.02)

    def local_port(self) -> int:
        """The UDP port this session talks from (the target's view of its master)."""
        return int(self.client.master.transport.sock.getsockname()[1])

    @property
    def healthy(self) -> bool:
        with self._lock:
            return self._client is not None and self._client.heartbeats_failed_in_a_row < 5

    # -- what the verbs need ---------------------------------------------------------------

    def read(self, name: str) -> float:
        return self.client.read(name)

    def read_many(self, names: list[str]) -> dict[str, float]:
        return self.client.read_many(names)

    def write(self, name: str, value: float, checked: bool = True) -> None:
        client = self.client
        (client.write if checked else client.write_unchecked)(name, value)

    def locked(self) -> bool:
        return self.client.calibration_locked()

    @contextlib.contextmanager
    def daq_slot(self) -> Iterator[None]:
        """One DAQ list at a time on the link (pyxcp serves one policy)."""
        if not self._daq.acquire(blocking=False):
            raise UserError("a DAQ stream through the supervising session is running already")
        try:
            yield
        finally:
            self._daq.release()

    # -- hand-over -----------------------------------------------------------------------------

    def yield_to(self, pid: int) -> None:
        """Give the link to process `pid` (a long-running verb) while the target is
        disarmed; it is taken back on `resume()` or when `pid` has exited."""
        if self.read("tm.state") in ARMED_STATES:
            raise UserError("the target is armed and this session supervises it: disarm first "
                            "(or use the verb through the supervising session)")
        if self._daq.locked():
            raise UserError("a DAQ stream (record, monitor) runs through this session")
        self.yielded_to = pid
        self._resume.clear()
        self.close(disarm=False)

    def resume(self) -> None:
        self._resume.set()

    def keep_alive(self, stop: threading.Event) -> None:
        """Background duty: take the link back after a hand-over (pre-empting a holder that
        died: its keyed session would otherwise stay), and reconnect after a lost link."""
        while not stop.wait(RECONNECT_S):
            with self._lock:
                holding = self._client is not None
            if holding and self.healthy:
                continue
            if holding:  # heartbeats keep failing: the session is gone (target restarted?)
                self.close(disarm=False)
            gone = self.yielded_to and not _pid_alive(self.yielded_to)
            if self.yielded_to and not (gone or self._resume.is_set()):
                continue
            try:
                # a keyed holder is pre-empted only when it is the process we handed the
                # link to and it died; another keyed master that took the link keeps it
                self.open(preempt="any" if gone else "unkeyed")
                print(f"supervise: link taken back (from pid {self.yielded_to})"
                      if self.yielded_to else "supervise: link re-established", flush=True)
                self.yielded_to = 0
            except UserError as exc:  # the holder has not let go yet, or the target is away
                print(f"supervise: retrying: {exc}", flush=True)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except OSError:
        return False
    try:  # a zombie no longer runs
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return True


# ---- the local API ------------------------------------------------------------------------


def _error(exc: Exception) -> dict[str, Any]:
    if isinstance(exc, XcpTargetError):
        return {"ok": False, "error": "target", "code": exc.code, "name": exc.name,
                "message": str(exc)}
    if isinstance(exc, XcpClientError):
        return {"ok": False, "error": "client", "message": str(exc)}
    first = (str(exc).splitlines() or [type(exc).__name__])[0]
    return {"ok": False, "error": "agent", "message": first}


class AgentServer(socketserver.ThreadingMixIn, socketserver.UnixStreamServer):
    """`sewt supervise`'s local socket: the supervising session for the one-shot verbs."""

    daemon_threads = True

    def __init__(self, path: Path, session: SupervisingSession) -> None:
        self.session = session
        self.stop = threading.Event()
        with contextlib.suppress(FileNotFoundError):
            path.unlink()
        old = os.umask(0o177)  # the socket is 0600 from its creation
        try:
            super().__init__(str(path), _Handler)
        finally:
            os.umask(old)
        self.path = path

    def answer(self, req: dict[str, Any]) -> dict[str, Any]:
        s, op = self.session, req.get("op")
        try:
            if op == "ping":
                port = s.local_port() if s.healthy else 0
                return {"ok": True, "pid": os.getpid(), "yielded_to": s.yielded_to,
                        "udp_port": port}
            if op == "read":
                return {"ok": True, "value": s.read(str(req["name"]))}
            if op == "read_many":
                return {"ok": True, "values": s.read_many([str(n) for n in req["names"]])}
            if op in ("write", "write_unchecked"):
                s.write(str(req["name"]), float(req["value"]), checked=op == "write")
                return {"ok": True}
            if op == "locked":
                return {"ok": True, "value": s.locked()}
            if op == "yield":
                s.yield_to(int(req["pid"]))
                return {"ok": True}
            if op == "resume":
                s.resume()
                return {"ok": True}
            if op == "quit":
                self.stop.set()
                return {"ok": True}
            return {"ok": False, "error": "agent", "message": f"unknown op {op!r}"}
        except Exception as exc:  # every failure is an answer to the verb, not a crash
            return _error(exc)

    @contextlib.contextmanager
    def daq_stream(self, names: list[str]) -> Iterator[DaqStream]:
        """One DAQ list on the session's link for a verb. The operator station overrides
        this: its own live stream already holds the link's one DAQ list."""
        session = self.session
        with session.daq_slot():
            client = session.client
            stream = client.start_daq(names)
            try:
                yield stream
            finally:
                client.stop_daq(stream)


class _Handler(socketserver.StreamRequestHandler):
    server: AgentServer

    def handle(self) -> None:
        for line in self.rfile:
            try:
                req = json.loads(line)
            except json.JSONDecodeError:
                req = {}
            if req.get("op") == "daq":
                self.stream_daq([str(n) for n in req.get("names", [])])
                return
            self.wfile.write((json.dumps(self.server.answer(req)) + "\n").encode())
            self.wfile.flush()

    def stream_daq(self, names: list[str]) -> None:
        """One DAQ list on the session's link, forwarded until the verb lets go."""
        try:
            with self.server.daq_stream(names) as stream:
                self._send_json({"ok": True, "header": stream.header})
                self._forward(stream.policy, len(stream.header))
        except (OSError, ValueError):
            return  # the verb went away
        except Exception as exc:
            with contextlib.suppress(OSError):
                self._send_json(_error(exc))

    def _send_json(self, doc: dict[str, Any]) -> None:
        self.wfile.write((json.dumps(doc) + "\n").encode())
        self.wfile.flush()

    def _forward(self, policy: Any, n_cols: int) -> None:
        while True:
            readable, _, _ = select.select([self.connection], [], [], DAQ_FORWARD_S)
            if readable:
                return  # a line or EOF: stop
            n = len(policy.rows)  # the DAQ thread appends; take what is there now
            if n == 0:
                continue
            rows = [v for r in policy.rows[:n] for v in r]
            self.wfile.write(FRAME.pack(n, n_cols)
                             + array.array("Q", policy.timestamps[:n]).tobytes()
                             + array.array("d", rows).tobytes())
            self.wfile.flush()
            del policy.rows[:n], policy.timestamps[:n]  # the verb keeps them, not the agent


def serve(path: Path, session: SupervisingSession) -> None:
    """Run the agent until `quit` (or SIGTERM/SIGINT via KeyboardInterrupt)."""
    with running(AgentServer(path, session)) as server:
        while not server.stop.wait(0.2):
            pass


@contextlib.contextmanager
def running(server: AgentServer) -> Iterator[AgentServer]:
    """The agent's threads (local API, link keeper) while the body runs; afterwards the
    session ends (an armed target is disarmed first) and the socket goes. `sewt supervise`
    waits in the body; the operator station serves its web page there."""
    session, path = server.session, server.path
    keeper = threading.Thread(target=session.keep_alive, args=(server.stop,), daemon=True)
    keeper.start()
    worker = threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.1},
                              daemon=True)
    worker.start()
    try:
        yield server
    finally:
        server.stop.set()
        keeper.join(timeout=5.0)
        session.close(disarm=True)  # first: when the API is gone, so is the session
        server.shutdown()
        server.server_close()
        with contextlib.suppress(FileNotFoundError):
            path.unlink()


# ---- the verbs' side ----------------------------------------------------------------------


class AgentError(RuntimeError):
    pass


def ask(path: Path, req: dict[str, Any], timeout_s: float = 5.0) -> dict[str, Any]:
    """One request to the agent; AgentError when there is none (or it does not answer)."""
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as sock:
        sock.settimeout(timeout_s)
        try:
            sock.connect(str(path))
            sock.sendall((json.dumps(req) + "\n").encode())
            data = b""
            while not data.endswith(b"\n"):
                chunk = sock.recv(65536)
                if not chunk:
                    break
                data += chunk
        except OSError as exc:
            raise AgentError(f"no supervising agent at {path} ({exc})") from None
    if not data:
        raise AgentError(f"no supervising agent at {path} (no answer)")
    answer: dict[str, Any] = json.loads(data)
    return answer


def agent_alive(path: Path) -> bool:
    try:
        res = ask(path, {"op": "ping"}, timeout_s=2.0)
    except AgentError:
        return False
    return bool(res.get("ok"))


class AgentClient:
    """What the one-shot verbs use of an XcpClient, served by the agent's session. Every
    request of one verb goes over one connection (opened at the first, closed by `close`):
    a new connection is a new handler thread in the agent, which on a loaded machine costs
    more than the request. `a2l` may be a function that loads it: called when a verb first
    needs the A2L (`sewt status` through the agent never does: its names are the agent's
    to resolve)."""

    keyed = True

    def __init__(self, path: Path, a2l: A2l | Callable[[], A2l], timeout_s: float = 5.0
                 ) -> None:
        self.path = path
        self._a2l = a2l
        self.timeout_s = timeout_s
        self._sock: socket.socket | None = None
        self._reader: Any = None
        self._lock = threading.Lock()

    def _exchange(self, req: dict[str, Any], timeout_s: float | None = None) -> dict[str, Any]:
        """One request and its answer line on the verb's connection; AgentError when there
        is no agent (or it does not answer within `timeout_s`, default the client's)."""
        with self._lock:
            try:
                if self._sock is None:
                    self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
                    self._sock.settimeout(timeout_s or self.timeout_s)
                    self._sock.connect(str(self.path))
                    self._reader = self._sock.makefile("rb")
                self._sock.settimeout(timeout_s or self.timeout_s)
                self._sock.sendall((json.dumps(req) + "\n").encode())
                line = self._reader.readline()
            except OSError as exc:
                self._drop()
                raise AgentError(f"no supervising agent at {self.path} ({exc})") from None
            if not line:
                self._drop()
                raise AgentError(f"no supervising agent at {self.path} (no answer)")
        answer: dict[str, Any] = json.loads(line)
        return answer

    @property
    def a2l(self) -> A2l:
        if not isinstance(self._a2l, A2l):
            self._a2l = self._a2l()
        return self._a2l

    def _drop(self) -> None:
        sock, self._sock, self._reader = self._sock, None, None
        if sock is not None:
            sock.close()

    def close(self) -> None:
        with self._lock:
            self._drop()

    def alive(self, timeout_s: float = 2.0) -> bool:
        """The agent answers a ping (as `agent_alive`, on this client's connection)."""
        try:
            return bool(self._exchange({"op": "ping"}, timeout_s).get("ok"))
        except AgentError:
            return False

    def _ask(self, req: dict[str, Any]) -> dict[str, Any]:
        return self._checked(self._exchange(req))

    @staticmethod
    def _checked(res: dict[str, Any]) -> dict[str, Any]:
        if res.get("ok"):
            return res
        if res.get("error") == "target":
            raise XcpTargetError(int(res["code"]), str(res["name"]), "agent")
        if res.get("error") == "client":
            raise XcpClientError(str(res["message"]))
        raise UserError(f"supervising agent: {res.get('message')}")

    def read(self, name: str) -> float:
        return float(self._ask({"op": "read", "name": name})["value"])

    def read_many(self, names: list[str]) -> dict[str, float]:
        """One request for all `names` (an agent of an older sewt, which does not know
        "read_many", is asked name by name)."""
        res = self._exchange({"op": "read_many", "names": list(names)})
        if res.get("error") == "agent" and "unknown op" in str(res.get("message")):
            return {n: self.read(n) for n in names}
        values = self._checked(res)["values"]
        return {n: float(values[n]) for n in names}

    def write(self, name: str, value: float) -> None:
        self._ask({"op": "write", "name": name, "value": value})

    def write_unchecked(self, name: str, value: float) -> None:
        self._ask({"op": "write_unchecked", "name": name, "value": value})

    def calibration_locked(self) -> bool:
        return bool(self._ask({"op": "locked"})["value"])

    def status(self) -> None:
        """The keep-alive of a long DAQ: the agent's heartbeat does the real work."""
        self._ask({"op": "ping"})

    def start_daq(self, names: list[str], event: str | None = None) -> DaqStream:
        del event  # the A2L's first event: the agent's client decides the same way
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        sock.connect(str(self.path))
        sock.sendall((json.dumps({"op": "daq", "names": list(names)}) + "\n").encode())
        reader = sock.makefile("rb")
        line = reader.readline()
        res = json.loads(line) if line else {"ok": False, "message": "no answer"}
        if not res.get("ok"):
            sock.close()
            if res.get("error") == "target":
                raise XcpTargetError(int(res["code"]), str(res["name"]), "agent DAQ")
            raise UserError(f"supervising agent: {res.get('message')}")
        policy = _ForwardedDaq(sock, reader)
        return DaqStream(list(res["header"]), policy)

    def stop_daq(self, stream: DaqStream) -> None:
        stream.policy.stop()


class _ForwardedDaq:
    """The verb's side of a DAQ stream through the agent: `rows` and `timestamps` grow as
    pyxcp's collector's would (host/xcp_client.py)."""

    def __init__(self, sock: socket.socket, reader: Any) -> None:
        self.sock, self.reader = sock, reader
        self.rows: list[list[float]] = []
        self.timestamps: list[int] = []
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self) -> None:
        with contextlib.suppress(OSError, ValueError):
            while head := self.reader.read(FRAME.size):
                n_rows, n_cols = FRAME.unpack(head)
                ts = array.array("Q")
                ts.frombytes(self.reader.read(8 * n_rows))
                vals = array.array("d")
                vals.frombytes(self.reader.read(8 * n_rows * n_cols))
                if sys.byteorder != "little":
                    ts.byteswap()
                    vals.byteswap()
                self.timestamps.extend(ts)
                self.rows.extend(list(vals[k * n_cols:(k + 1) * n_cols]) for k in range(n_rows))

    def stop(self) -> None:
        with contextlib.suppress(OSError):
            self.sock.sendall(b"stop\n")
        self._thread.join(timeout=2.0)  # the frames already under way
        self.sock.close()


@contextlib.contextmanager
def handed_over(path: Path) -> Iterator[None]:
    """While the body runs, the agent (if any) has yielded the link to this process."""
    if not path.exists() or not agent_alive(path):
        yield
        return
    res = ask(path, {"op": "yield", "pid": os.getpid()})
    if not res.get("ok"):
        raise UserError(f"supervising agent: {res.get('message')}")
    try:
        yield
    finally:
        with contextlib.suppress(AgentError):
            ask(path, {"op": "resume"})
