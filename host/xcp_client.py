"""Host XCP master for the sewt target: pyxcp driven by the A2L that sewt generates.

Everything the client needs about the target comes from the A2L: the UDP endpoint
(IF_DATA XCP_ON_UDP_IP), the event channel (IF_DATA DAQ EVENT), and every measurement's
and characteristic's address, type and limits. The seed & key secret comes from the key
file written at deploy; the key for a seed is HMAC-SHA256(secret, seed).

After `unlock()` the session is keyed (docs/xcp.md, "Authenticated commands"): every write
goes out as an authenticated USER_CMD (counter + 16-byte tag from the session key), a
heartbeat thread keeps the target's supervision fresh (`supervise=True`, the default), and
`close()` ends the session with an authenticated DISCONNECT. Callers see the same
read/write API as before.

    with XcpClient(A2l.load("sewt.a2l"), secret) as xcp:
        xcp.unlock()
        xcp.read("phi_rad")
        xcp.write("k_rate_1_s", 8.0)
        samples = xcp.daq(["step_counter", "phi_rad"], seconds=2.0)
"""

from __future__ import annotations

import contextlib
import re
import socket
import struct
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any, NamedTuple

# pyxcp datatypes (DAQ) and struct formats (UPLOAD/DOWNLOAD) for each A2L datatype.
_TYPES: dict[str, tuple[str, str]] = {
    "UBYTE": ("U8", "<B"),
    "SBYTE": ("I8", "<b"),
    "UWORD": ("U16", "<H"),
    "SWORD": ("I16", "<h"),
    "ULONG": ("U32", "<I"),
    "SLONG": ("I32", "<i"),
    "A_UINT64": ("U64", "<Q"),
    "A_INT64": ("I64", "<q"),
    "FLOAT32_IEEE": ("F32", "<f"),
    "FLOAT64_IEEE": ("F64", "<d"),
}
RESOURCE_CAL_PAG = 0x01
CMD_USER = 0xF1
PID_ERR = 0xFE
USER_AUTH_DOWNLOAD, USER_HEARTBEAT, USER_AUTH_DISCONNECT = 0x01, 0x02, 0x03
USER_DISARM, USER_HELLO, USER_PREEMPT, USER_AUTH_UPLOAD = 0x04, 0x05, 0x06, 0x07
TAG_BYTES = 16
SESSION_LABEL = b"sewt-xcp-session-v1"
PREEMPT_LABEL = b"sewt-xcp-preempt-v1"
ANSWER_LABEL = b"sewt-xcp-answer-v1"
HEARTBEAT_S = 0.1
MIN_MAX_CTO = 8  # the smallest MAX_CTO XCP allows: SHORT_UPLOAD of 7 bytes always fits
MERGE_GAP_BYTES = 16  # neighbours this close share one SHORT_UPLOAD (the gap is read, dropped)


class XcpClientError(RuntimeError):
    """A request the client refuses before it reaches the target (unknown name, limits)."""


class XcpTargetError(RuntimeError):
    """The target answered with an XCP error packet (e.g. ERR_ACCESS_LOCKED)."""

    def __init__(self, code: int, name: str, service: str) -> None:
        super().__init__(f"{service}: {name} (0x{code:02X})")
        self.code = code
        self.name = name


# ---- A2L -----------------------------------------------------------------------------------

_TOKEN = re.compile(r'"((?:[^"\\]|\\.)*)"|(/\*.*?\*/)|(//[^\n]*)|(\S+)', re.S)


def _tokens(text: str) -> Iterator[str]:
    for m in _TOKEN.finditer(text):
        if m.group(1) is not None:
            yield '"' + m.group(1).replace('\\"', '"')
        elif m.group(4) is not None:
            yield m.group(4)


# The records here are NamedTuples and plain classes, not dataclasses: `dataclasses` imports
# `inspect` (a few ms), which every one-shot verb would pay (issue 14).


class Signal(NamedTuple):
    name: str
    kind: str  # "MEASUREMENT" | "CHARACTERISTIC"
    address: int
    datatype: str
    unit: str
    lo: float
    hi: float
    doc: str = ""  # the A2L's description (recordings carry it as each channel's comment)

    @property
    def size(self) -> int:
        return struct.calcsize(_TYPES[self.datatype][1])

    def pack(self, value: float) -> bytes:
        fmt = _TYPES[self.datatype][1]
        return struct.pack(fmt, value if fmt[-1] in "fd" else int(value))

    def unpack(self, data: bytes) -> float:
        return float(struct.unpack(_TYPES[self.datatype][1], data[: self.size])[0])


class A2l:
    """The part of an A2L that a master needs: endpoint, events, signals. `transport`
    "tcp": XCP on TCP (the A2L's XCP_ON_TCP_IP, or the session's)."""

    def __init__(self, host: str = "127.0.0.1", port: int = 5555, transport: str = "udp",
                 events: dict[str, int] | None = None,
                 signals: dict[str, Signal] | None = None) -> None:
        self.host, self.port, self.transport = host, port, transport
        self.events: dict[str, int] = {} if events is None else events
        self.signals: dict[str, Signal] = {} if signals is None else signals

    def __repr__(self) -> str:
        return (f"A2l(host={self.host!r}, port={self.port!r}, transport={self.transport!r}, "
                f"{len(self.events)} events, {len(self.signals)} signals)")

    @classmethod
    def load(cls, path: Path | str) -> A2l:
        return cls.parse(Path(path).read_text(encoding="utf-8"))

    @classmethod
    def parse(cls, text: str) -> A2l:
        out = cls()
        toks = list(_tokens(text))
        record_types: dict[str, str] = {}
        i = 0
        while i < len(toks):
            if toks[i] != "/begin" or i + 1 >= len(toks):
                i += 1
                continue
            block = toks[i + 1]
            end = _block_end(toks, i)
            body = toks[i + 2 : end]
            if block == "RECORD_LAYOUT":
                record_types[body[0]] = body[3]
            elif block == "MEASUREMENT":
                out._add(_measurement(body))
            elif block == "CHARACTERISTIC":
                out._add(_characteristic(body, record_types))
            elif block in ("XCP_ON_UDP_IP", "XCP_ON_TCP_IP"):
                out.port = int(body[1], 0)
                out.transport = "tcp" if block == "XCP_ON_TCP_IP" else "udp"
                if "ADDRESS" in body:
                    out.host = body[body.index("ADDRESS") + 1].lstrip('"')
            elif block == "EVENT":
                out.events[body[0].lstrip('"')] = int(body[2], 0)
            if block in ("MEASUREMENT", "CHARACTERISTIC", "RECORD_LAYOUT", "EVENT"):
                i = end + 1  # leaf blocks: skip their bodies
            else:
                i += 2  # containers (PROJECT, MODULE, IF_DATA, DAQ, ...): descend
        return out

    def _add(self, sig: Signal) -> None:
        self.signals[sig.name] = sig

    def __getitem__(self, name: str) -> Signal:
        try:
            return self.signals[name]
        except KeyError:
            raise XcpClientError(f"A2L: no measurement or characteristic '{name}'") from None


def _block_end(toks: list[str], start: int) -> int:
    depth = 0
    for j in range(start, len(toks)):
        if toks[j] == "/begin":
            depth += 1
        elif toks[j] == "/end":
            depth -= 1
            if depth == 0:
                return j
    raise ValueError(f"A2L: /begin {toks[start + 1]} without /end")


def _keyword(body: list[str], key: str, default: str = "") -> str:
    return body[body.index(key) + 1] if key in body else default


def _measurement(b: list[str]) -> Signal:
    # name "long id" datatype conversion resolution accuracy lower upper [keywords]
    unit = _keyword(b, "PHYS_UNIT", '"').lstrip('"')
    addr = int(_keyword(b, "ECU_ADDRESS", "0"), 0)
    return Signal(b[0], "MEASUREMENT", addr, b[2], unit, float(b[6]), float(b[7]),
                  b[1].lstrip('"'))


def _characteristic(b: list[str], record_types: dict[str, str]) -> Signal:
    # name "long id" VALUE address record_layout maxdiff conversion lower upper [keywords]
    unit = _keyword(b, "PHYS_UNIT", '"').lstrip('"')
    return Signal(
        b[0], "CHARACTERISTIC", int(b[3], 0), record_types[b[4]], unit, float(b[7]), float(b[8]),
        b[1].lstrip('"'),
    )


# ---- seed & key ----------------------------------------------------------------------------


def _hmac_sha256(key: bytes, data: bytes) -> bytes:
    """HMAC-SHA256, imported when first needed: hashlib loads OpenSSL (a few ms), which a
    one-shot verb served by the agent never needs (issue 14)."""
    import hashlib
    import hmac

    return hmac.new(key, data, hashlib.sha256).digest()


def key_from_seed(secret: bytes, seed: bytes) -> bytes:
    """The key the target expects: HMAC-SHA256(secret, seed)."""
    return _hmac_sha256(secret, seed)


def seed_n_key(secret: bytes, seen: dict[int, bytes] | None = None
               ) -> Callable[[int, bytes], bytes]:
    """pyxcp's `seed_n_key_function`: (resource, seed) → key. Each seed is kept in `seen`
    by resource (the CAL/PAG seed is the input of the session key)."""

    def function(resource: int, seed: bytes) -> bytes:
        if seen is not None:
            seen[int(resource)] = bytes(seed)
        return key_from_seed(secret, bytes(seed))  # one secret for every resource

    return function


def session_key(secret: bytes, seed: bytes) -> bytes:
    """The key of one unlocked session: HMAC-SHA256(secret, label ‖ CAL/PAG seed)."""
    return _hmac_sha256(secret, SESSION_LABEL + seed)


def auth_tag(key: bytes, packet: bytes) -> bytes:
    """The 16-byte tag of an authenticated command: HMAC-SHA256(session key, packet)."""
    return _hmac_sha256(key, packet)[:TAG_BYTES]


def auth_packet(key: bytes, sub: int, body: bytes, counter: int) -> bytes:
    """USER_CMD `sub` authenticated: F1 sub body[0:2] counter:u32 body[2:] tag[16]."""
    head = bytes([CMD_USER, sub]) + body[:2] + struct.pack("<I", counter) + body[2:]
    return head + auth_tag(key, head)


def answer_tag(key: bytes, counter: int, answer: bytes) -> bytes:
    """The tag the target appends to its answer (FF… or FE code) to the authenticated
    command with `counter`: HMAC-SHA256(K, label ‖ counter:u32 ‖ answer)[0:16]."""
    return _hmac_sha256(key, ANSWER_LABEL + struct.pack("<I", counter) + answer)[:TAG_BYTES]


def auth_download(key: bytes, address: int, data: bytes, counter: int) -> bytes:
    """The authenticated write of `data` at `address` (the address travels in the packet)."""
    return auth_packet(key, USER_AUTH_DOWNLOAD,
                       bytes([len(data), 0]) + struct.pack("<I", address) + data, counter)


def preempt_tag(secret: bytes, challenge: bytes) -> bytes:
    return _hmac_sha256(secret, PREEMPT_LABEL + challenge)[:TAG_BYTES]


def _framed_response(recv: Callable[[], bytes]) -> bytes | None:
    """The first RES or ERR among the XCP messages `recv` returns (EVs, DTOs skipped)."""
    data = recv()
    while len(data) >= 5:
        size = struct.unpack_from("<H", data)[0]
        if data[4] in (0xFF, 0xFE):  # RES or ERR, not an EV/DTO
            return data[4 : 4 + size]
        data = data[4 + size :] or recv()
    return None


def _recv_stream(sock: socket.socket) -> Callable[[], bytes]:
    """TCP: whole messages out of the byte stream (one per call)."""
    buf = bytearray()

    def recv() -> bytes:
        while len(buf) < 4 or len(buf) < 4 + struct.unpack_from("<H", buf)[0]:
            chunk = sock.recv(4096)
            if not chunk:
                raise OSError("connection closed")
            buf.extend(chunk)
        size = 4 + struct.unpack_from("<H", buf)[0]
        out = bytes(buf[:size])
        del buf[:size]
        return out

    return recv


def raw_user_command(host: str, port: int, body: bytes, timeout_s: float = 1.0,
                     sock: socket.socket | None = None, transport: str = "udp"
                     ) -> bytes | None:
    """One USER_CMD outside any session (DISARM, HELLO), over a plain UDP socket or a TCP
    connection of its own (`transport="tcp"`): the response packet, or None without an
    answer."""
    packet = bytes([CMD_USER]) + body
    frame = struct.pack("<HH", len(packet), 0) + packet
    end = time.monotonic() + timeout_s
    if transport == "tcp":
        try:
            with sock or socket.create_connection((host, port), timeout=timeout_s) as s:
                s.settimeout(timeout_s)
                s.sendall(frame)
                return _framed_response(_recv_stream(s))
        except OSError:
            return None
    own = sock is None
    s = sock or socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        s.settimeout(timeout_s)
        s.sendto(frame, (host, port))
        while time.monotonic() < end:
            res = _framed_response(lambda: s.recv(2048))
            if res is not None:
                return res
        return None
    except OSError:
        return None
    finally:
        if own:
            s.close()


def send_disarm(host: str, port: int, timeout_s: float = 1.0, attempts: int = 3,
                transport: str = "udp") -> bool:
    """DISARM from any source: needs no session and no key (the safe direction). True when
    the target acknowledged it."""
    for _ in range(attempts):
        res = raw_user_command(host, port, bytes([USER_DISARM]), timeout_s, transport=transport)
        if res is not None:
            return res[:1] == b"\xff"
    return False


class Hello(NamedTuple):
    challenge: bytes
    keyed: bool  # the current session is keyed (a supervising master, maybe)
    connected: bool


def hello(host: str, port: int, timeout_s: float = 1.0, transport: str = "udp"
          ) -> Hello | None:
    """Ask the target (any source, any session state) for its pre-emption challenge; None
    when nothing answers: no target on that port."""
    res = raw_user_command(host, port, bytes([USER_HELLO]), timeout_s, transport=transport)
    if res is None or res[:1] != b"\xff" or len(res) < 19:
        return None
    return Hello(res[1:17], bool(res[17]), bool(res[18]))


def read_secret(path: Path | str) -> bytes:
    """The deploy-time key file: hex digits (whitespace ignored)."""
    return bytes.fromhex("".join(Path(path).read_text().split()))


# ---- the client ----------------------------------------------------------------------------


class DaqResult(NamedTuple):
    names: list[str]
    timestamps_ns: list[int]
    rows: list[list[float]]

    def column(self, name: str) -> list[float]:
        k = self.names.index(name)
        return [r[k] for r in self.rows]

    def sample(self, i: int) -> dict[str, float]:
        """Sample i by name (pyxcp may reorder the list's entries to pack its ODTs)."""
        return dict(zip(self.names, self.rows[i], strict=True))


class XcpClient:
    """pyxcp Master on the A2L's endpoint (UDP, or TCP when a2l.transport is "tcp"). Use as
    a context manager.

    `supervise`: after unlock, send the authenticated heartbeat every HEARTBEAT_S, making
    this session the target's supervising session (arming needs one). `preempt`: when
    another master holds the link, take it over with the key ("unkeyed": only from a
    master that has not unlocked; "any": also from a keyed one, e.g. a crashed host)."""

    def __init__(
        self,
        a2l: A2l,
        secret: bytes | None = None,
        timeout_s: float = 2.0,
        host: str | None = None,
        supervise: bool = True,
        preempt: str = "unkeyed",
    ) -> None:
        import logging

        from pyxcp import Master
        from pyxcp.config import create_application_from_config

        self.a2l = a2l
        self.host = host or a2l.host
        self.secret = secret
        self.supervise = supervise
        self.preempt = preempt
        self._seeds: dict[int, bytes] = {}
        config: dict[str, Any] = {
            "Transport": {
                "Eth": {"host": self.host, "port": a2l.port,
                        "protocol": "TCP" if a2l.transport == "tcp" else "UDP"},
            },
            # pyxcp's error handler retries and finally raises SystemExit; an XCP error is
            # an answer this client passes on as XcpTargetError.
            "General": {"disable_error_handling": True},
        }
        if secret is not None:
            config["General"]["seed_n_key_function"] = seed_n_key(secret, self._seeds)
        self._can_unlock = secret is not None
        self._app = create_application_from_config(config, log_level=logging.WARNING)
        self._app.transport.timeout = timeout_s
        self.master = Master("eth", config=self._app)
        _enlarge_receive_buffer(self.master.transport.sock)
        # one lock around every exchange, and around every sequence that depends on the
        # slave's MTA, so a concurrent read cannot redirect a write
        self._lock = threading.RLock()
        self._session_key: bytes | None = None
        self._counter = 0
        self._stop = threading.Event()
        self._heartbeat: threading.Thread | None = None
        self.heartbeats_failed = 0
        self.heartbeats_failed_in_a_row = 0
        self.foreign_answers = 0  # answers without this session's tag, skipped
        self._timeout_s = timeout_s

    def __enter__(self) -> XcpClient:
        self.master.transport.connect()  # the socket (pyxcp's Master.__enter__ does this)
        self._take_over()
        self.master.connect()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _take_over(self) -> None:
        """With the key, pre-empt a master that holds the link, if the policy allows (HELLO
        says whether there is one and whether it is keyed). Without, CONNECT goes unanswered
        while another master is connected."""
        from pyxcp.types import XcpResponseError

        if self.secret is None or self.preempt == "never":
            return
        info = hello(self.host, self.a2l.port, transport=self.a2l.transport)
        if info is None or not info.connected or (info.keyed and self.preempt != "any"):
            return
        with self._lock, contextlib.suppress(XcpResponseError):  # wrong key, back-off
            self.master.transport.request(_user_command(), USER_PREEMPT, 0, 0,
                                          *preempt_tag(self.secret, info.challenge))

    @property
    def keyed(self) -> bool:
        return self._session_key is not None

    def close(self) -> None:
        self._stop.set()
        if self._heartbeat is not None:
            self._heartbeat.join(timeout=2.0)
        try:
            with self._lock:
                if self._session_key is not None:
                    self._authenticated(USER_AUTH_DISCONNECT, b"\x00\x00")
                    self._session_key = None
                else:
                    self.master.disconnect()
        except Exception:  # the link may be gone already; closing must not fail
            pass
        finally:
            self.master.close()

    # -- session -----------------------------------------------------------------------------

    def _call(self, service: str, fn: Callable[..., Any], *args: Any) -> Any:
        from pyxcp.types import XcpResponseError

        with self._lock:
            self._drop_stale_responses()
            try:
                return fn(*args)
            except XcpResponseError as exc:
                code = exc.get_error_code()
                raise XcpTargetError(int(code), getattr(code, "name", str(code)), service) from None

    def _drop_stale_responses(self) -> None:
        """Every exchange runs under the lock, so a response queued before a request is not
        its answer: a late one after a timeout, or the answer to a packet someone else sent
        in this session's name. Dropped, or pyxcp would pair it with the next request."""
        transport = self.master.transport
        with transport.resQueue_condition:
            transport.resQueue.clear()

    def status(self) -> Any:
        return self._call("GET_STATUS", self.master.getStatus)

    def calibration_locked(self) -> bool:
        return bool(self.status().resourceProtectionStatus.calpag)

    def unlock(self) -> None:
        """GET_SEED / UNLOCK for every resource the slave protects (CONNECT says which it
        supports, GET_STATUS which are locked); then the session key from the CAL/PAG seed,
        and the heartbeat if this client supervises."""
        with self._lock:
            self._seeds.clear()
            self._call("UNLOCK", self.master.cond_unlock)
            seed = self._seeds.get(RESOURCE_CAL_PAG)
            if seed is not None and self.secret is not None:
                self._session_key = session_key(self.secret, seed)
                self._counter = 0
        if self.supervise and self.keyed and self._heartbeat is None:
            self.heartbeat()  # supervised from now, not from the first tick
            self._heartbeat = threading.Thread(target=self._beat, name="xcp-heartbeat",
                                               daemon=True)
            self._heartbeat.start()

    def _authenticated(self, sub: int, body: bytes) -> bytes:
        """USER_CMD `sub`: F1 sub body[0:2] counter:u32 body[2:] tag[16]. The answer is the
        first whose tag binds it to this counter (`answer_tag`); every other answer that
        arrives meanwhile (a forger's refusal, a late one) is counted in `foreign_answers`
        and skipped. Returns the answer's bytes after FF, without the tag."""
        assert self._session_key is not None
        with self._lock:
            self._counter += 1
            packet = auth_packet(self._session_key, sub, body, self._counter)
            self._drop_stale_responses()
            transport = self.master.transport
            with transport.command_lock:
                transport.send(transport._prepare_request(_user_command(), *packet[1:]))
                answer = self._tagged_answer(self._session_key, self._counter)
        if answer[0] == PID_ERR:
            from pyxcp.types import XcpError

            code = answer[1] if len(answer) > 1 else 0
            raise XcpTargetError(code, str(XcpError.parse(bytes([code]))), f"USER_CMD {sub:#04x}")
        return answer[1:]

    def _tagged_answer(self, key: bytes, counter: int) -> bytes:
        """The answer (tag removed) to the command sent with `counter`, within the timeout."""
        import hmac

        from pyxcp.types import XcpTimeoutError

        transport = self.master.transport
        deadline = time.monotonic() + self._timeout_s
        with transport.resQueue_condition:
            while True:
                while transport.resQueue:
                    pdu = bytes(transport.resQueue.popleft())
                    body, tag = pdu[:-TAG_BYTES], pdu[-TAG_BYTES:]
                    if len(body) >= 1 and hmac.compare_digest(tag, answer_tag(key, counter,
                                                                                body)):
                        return body
                    self.foreign_answers += 1
                left = deadline - time.monotonic()
                if left <= 0:
                    raise XcpTimeoutError(f"no tagged answer to authenticated command {counter}")
                transport.resQueue_condition.wait(timeout=min(left, 0.1))

    def heartbeat(self) -> None:
        """One authenticated heartbeat: the target's supervision is fresh again."""
        self._authenticated(USER_HEARTBEAT, b"\x00\x00")

    def _beat(self) -> None:
        while not self._stop.wait(HEARTBEAT_S):
            try:
                self.heartbeat()
                self.heartbeats_failed_in_a_row = 0
            except Exception:  # a lost response: the next beat retries; counted
                self.heartbeats_failed += 1
                self.heartbeats_failed_in_a_row += 1

    # -- memory ------------------------------------------------------------------------------

    def read_raw(self, address: int, size: int) -> bytes:
        """In a keyed session an AUTH_UPLOAD, whose tagged answer cannot be a forger's;
        otherwise SHORT_UPLOAD."""
        if self._session_key is not None:
            data = self._authenticated(USER_AUTH_UPLOAD,
                                       bytes([size, 0]) + struct.pack("<I", address))
        else:
            data = bytes(self._call("SHORT_UPLOAD", self.master.shortUpload, size, address, 0))
        if len(data) < size:  # a stray answer (to a packet sent in this session's name)
            raise XcpClientError(f"SHORT_UPLOAD of {size} bytes answered with {len(data)}")
        return data

    def read(self, name: str) -> float:
        sig = self.a2l[name]
        return sig.unpack(self.read_raw(sig.address, sig.size))

    def max_upload(self) -> int:
        """The most bytes one read carries: MAX_CTO (from CONNECT) − 1, less the answer's
        tag in a keyed session."""
        cto = getattr(getattr(self.master, "slaveProperties", None), "maxCto", None)
        most = (int(cto) if isinstance(cto, int) and cto >= MIN_MAX_CTO else MIN_MAX_CTO) - 1
        return most - TAG_BYTES if self._session_key is not None else most

    def read_many(self, names: Sequence[str]) -> dict[str, float]:
        """Several signals in as few SHORT_UPLOADs as their addresses allow (`upload_spans`):
        `sewt status` reads 18 signals in 3 exchanges instead of 18. A span the target
        refuses (its gap is outside every area the target serves) is read signal by
        signal, so the answer is always the one `read` would give for each name."""
        sigs = [self.a2l[n] for n in dict.fromkeys(names)]
        values: dict[str, float] = {}
        for address, size, members in upload_spans(sigs, self.max_upload()):
            try:
                data = self.read_raw(address, size)
            except XcpTargetError:
                if len(members) == 1:
                    raise
                values.update((s.name, self.read(s.name)) for s in members)
                continue
            values.update((s.name, s.unpack(data[s.address - address:])) for s in members)
        return {n: values[n] for n in names}

    def write(self, name: str, value: float) -> None:
        """Write a characteristic after checking the A2L limits here as well."""
        sig = self.a2l[name]
        if sig.kind != "CHARACTERISTIC":
            raise XcpClientError(f"'{name}' is a measurement, not a characteristic")
        if not sig.lo <= value <= sig.hi:
            raise XcpClientError(f"'{name}' = {value!r} outside [{sig.lo!r}, {sig.hi!r}]")
        self.write_unchecked(name, value)

    def write_unchecked(self, name: str, value: float) -> None:
        """Send the write even if the A2L limits say no (the target must refuse it)."""
        sig = self.a2l[name]
        self.write_raw(sig.address, sig.pack(value))

    def write_raw(self, address: int, data: bytes) -> None:
        """Authenticated download in a keyed session (the address travels in the packet, no
        MTA); otherwise SET_MTA + DOWNLOAD under one lock."""
        if self._session_key is not None:
            self._authenticated(USER_AUTH_DOWNLOAD,
                                bytes([len(data), 0]) + struct.pack("<I", address) + data)
            return
        with self._lock:
            self._call("SET_MTA", self.master.setMta, address, 0)
            self._call("DOWNLOAD", self.master.download, data)

    # -- DAQ ---------------------------------------------------------------------------------

    def start_daq(self, names: Sequence[str], event: str | None = None,
                  prescaler: int = 1) -> DaqStream:
        """Start one DAQ list of `names` on the event (default: the A2L's first), sampled
        every `prescaler`-th event."""
        from pyxcp.daq_stim import DaqList

        event_name = event or next(iter(self.a2l.events))
        sigs = [self.a2l[n] for n in names]
        daq_list = DaqList(
            name="sewt",
            event_num=self.a2l.events[event_name],
            stim=False,
            enable_timestamps=True,
            measurements=[(s.name, s.address, 0, _TYPES[s.datatype][0]) for s in sigs],
            priority=0,
            prescaler=prescaler,
        )
        policy = _collector([daq_list])
        if self._can_unlock:  # the target locks DAQ until seed & key (as it locks writes)
            self._call("UNLOCK", self.master.cond_unlock, "daq")
        with self._lock:
            policy.xcp_master = self.master
            with self.master.transport.policy_lock:
                self.master.transport.policy = policy
            policy.setup()
            policy.start()
        return DaqStream([h[0] for h in daq_list.headers], policy)

    def stop_daq(self, stream: DaqStream) -> None:
        with self._lock:
            stream.policy.stop()
        time.sleep(0.05)  # let the listener drain what is already on the socket

    def daq(
        self,
        names: Sequence[str],
        seconds: float,
        event: str | None = None,
        keepalive_s: float = 0.1,
        during: Callable[[], None] | None = None,
    ) -> DaqResult:
        """One DAQ list of `names` on the event (default: the A2L's first), for `seconds`.

        GET_STATUS goes out every `keepalive_s` meanwhile, so the target's link supervision
        sees a live master during a long measurement. `during` runs once, half-way."""
        stream = self.start_daq(names, event)
        start = time.monotonic()
        end = start + seconds
        try:
            while time.monotonic() < end:
                time.sleep(min(keepalive_s, max(0.0, end - time.monotonic())))
                self.status()
                if during is not None and time.monotonic() >= start + seconds / 2:
                    during()
                    during = None
        finally:
            self.stop_daq(stream)
        return DaqResult(stream.header, stream.policy.timestamps, stream.policy.rows)


def upload_spans(sigs: Sequence[Signal], max_bytes: int, gap: int = MERGE_GAP_BYTES
                 ) -> list[tuple[int, int, list[Signal]]]:
    """(address, size, members) of the uploads that read `sigs`: signals in address order,
    a neighbour joined to the span before it when it starts at most `gap` bytes after the
    span's end and the span stays within `max_bytes`."""
    spans: list[tuple[int, int, list[Signal]]] = []
    for sig in sorted(sigs, key=lambda s: (s.address, s.size)):
        if spans:
            start, size, members = spans[-1]
            end = max(start + size, sig.address + sig.size)
            if sig.address <= start + size + gap and end - start <= max_bytes:
                spans[-1] = (start, end - start, [*members, sig])
                continue
        spans.append((sig.address, sig.size, [sig]))
    return spans


def _user_command() -> Any:
    from pyxcp.types import Command

    return Command.USER_CMD


class DaqStream(NamedTuple):
    """A running DAQ list: the column names as pyxcp ordered them, and its collector."""

    header: list[str]
    policy: Any


RECEIVE_BUFFER_BYTES = 4 << 20


def _enlarge_receive_buffer(sock: socket.socket) -> None:
    """Room for ~1.5 s of 1 kHz DAQ: a Python master can stall (GC, a busy machine) and
    UDP drops whatever does not fit. SO_RCVBUFFORCE (root) passes net.core.rmem_max."""
    for opt in (getattr(socket, "SO_RCVBUFFORCE", None), socket.SO_RCVBUF):
        if opt is None:
            continue
        try:
            sock.setsockopt(socket.SOL_SOCKET, opt, RECEIVE_BUFFER_BYTES)
            return
        except OSError:
            continue


def _collector(daq_lists: list[Any]) -> Any:
    import logging

    from pyxcp.daq_stim import DaqOnlinePolicy

    class Collector(DaqOnlinePolicy):  # type: ignore[misc]
        def __init__(self, lists: list[Any]) -> None:
            # an explicit logger: without one pyxcp looks up its global application, which
            # parses sys.argv
            super().__init__(lists, logger=logging.getLogger("sewt.xcp.daq"))
            self.pid_off = False  # pyxcp 0.29 sets this only on its application path (CAN only)
            self.rows: list[list[float]] = []
            self.timestamps: list[int] = []

        def initialize(self) -> None:
            pass

        def finalize(self) -> None:
            pass

        def on_daq_list(self, daq_list: int, ts0: int, ts1: int, payload: list[Any]) -> None:
            del daq_list, ts0
            self.timestamps.append(int(ts1))
            self.rows.append([float(v) for v in payload])

    return Collector(daq_lists)


def main(argv: Sequence[str] | None = None) -> int:
    """`python -m sewt.host.xcp_client A2L [--key FILE] read NAME | write NAME VALUE |
    daq SECONDS NAME...` — a manual check of a running target through its A2L."""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m sewt.host.xcp_client", description=main.__doc__)
    ap.add_argument("a2l", type=Path)
    ap.add_argument("--key", type=Path, help="deploy key file (hex); needed to write")
    ap.add_argument("verb", choices=["read", "write", "daq"])
    ap.add_argument("args", nargs="+")
    a = ap.parse_args(argv)
    secret = read_secret(a.key) if a.key else None
    try:
        with XcpClient(A2l.load(a.a2l), secret) as xcp:
            if a.verb == "read":
                for name in a.args:
                    print(f"{name} = {xcp.read(name)!r} {xcp.a2l[name].unit}")
            elif a.verb == "write":
                xcp.unlock()
                xcp.write(a.args[0], float(a.args[1]))
                print(f"{a.args[0]} = {xcp.read(a.args[0])!r}")
            else:
                res = xcp.daq(a.args[1:], seconds=float(a.args[0]))
                print(f"{len(res.rows)} samples of {', '.join(res.names)}")
    except (XcpClientError, XcpTargetError) as exc:
        print(f"error: {exc}")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
