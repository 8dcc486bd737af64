"""python-can interface `sewt-udp`: CAN frames over UDP in the cannelloni wire format.

    bus = can.Bus(interface="sewt-udp", channel="127.0.0.1:20000")   # the target's CAN port
    bus.send(can.Message(arbitration_id=0x100, data=b"\\x10\\x00", is_extended_id=False))

Registered through the `can.interface` entry point in pyproject.toml. Each `send` is one
datagram (cannelloni version 2, op DATA): header `version u8 | op u8 | seq u8 | count u16`
then `can_id u32 | len u8 | data`, all big-endian; `send_batch` packs several frames into
one datagram, as cannelloni does. Frames sent to `local_port` are received by `recv`, so a
cannelloni instance on a real bus can talk to this bus both ways.
"""

from __future__ import annotations

import select
import socket
import struct
import time
from collections.abc import Iterable

import can

VERSION = 2
OP_DATA = 0
EFF_FLAG = 0x80000000
RTR_FLAG = 0x40000000
ERR_FLAG = 0x20000000
FD_LEN_FLAG = 0x80
_HEADER = struct.Struct(">BBBH")


def parse_endpoint(channel: str) -> tuple[str, int]:
    host, sep, port = str(channel).rpartition(":")
    if not sep or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"sewt-udp channel must be HOST:PORT, got {channel!r}")
    return host or "127.0.0.1", int(port)


def encode_frame(msg: can.Message) -> bytes:
    can_id = msg.arbitration_id | (EFF_FLAG if msg.is_extended_id else 0)
    can_id |= RTR_FLAG if msg.is_remote_frame else 0
    can_id |= ERR_FLAG if msg.is_error_frame else 0
    data = bytes(msg.data or b"")
    if msg.is_fd:
        flags = (0x01 if msg.bitrate_switch else 0) | (0x02 if msg.error_state_indicator else 0)
        return struct.pack(">IBB", can_id, len(data) | FD_LEN_FLAG, flags) + data
    if msg.is_remote_frame:
        return struct.pack(">IB", can_id, msg.dlc)
    return struct.pack(">IB", can_id, len(data)) + data


def encode_datagram(messages: Iterable[can.Message], seq: int) -> bytes:
    frames = [encode_frame(m) for m in messages]
    return _HEADER.pack(VERSION, OP_DATA, seq & 0xFF, len(frames)) + b"".join(frames)


def decode_datagram(data: bytes, timestamp: float, channel: str) -> list[can.Message]:
    """Frames of one datagram; a malformed datagram yields none (never half)."""
    if len(data) < _HEADER.size:
        return []
    version, op, _seq, count = _HEADER.unpack_from(data)
    if version != VERSION or op != OP_DATA:
        return []
    out, at = [], _HEADER.size
    for _ in range(count):
        if at + 5 > len(data):
            return []
        can_id, length = struct.unpack_from(">IB", data, at)
        at += 5
        is_fd = bool(length & FD_LEN_FLAG)
        length &= ~FD_LEN_FLAG
        flags = 0
        if is_fd:
            if at >= len(data):
                return []
            flags = data[at]
            at += 1
        remote = bool(can_id & RTR_FLAG) and not is_fd
        size = 0 if remote else length
        if length > (64 if is_fd else 8) or at + size > len(data):
            return []
        extended = bool(can_id & EFF_FLAG)
        out.append(can.Message(
            timestamp=timestamp,
            arbitration_id=can_id & (0x1FFFFFFF if extended else 0x7FF),
            is_extended_id=extended, is_remote_frame=remote,
            is_error_frame=bool(can_id & ERR_FLAG), is_fd=is_fd,
            bitrate_switch=bool(flags & 0x01), error_state_indicator=bool(flags & 0x02),
            dlc=length, data=data[at:at + size], channel=channel, is_rx=True,
        ))
        at += size
    return out if at == len(data) else []


class UdpCanBus(can.BusABC):
    """CAN over UDP (cannelloni format). `channel` is the peer "HOST:PORT" frames go to."""

    def __init__(
        self,
        channel: str,
        can_filters: can.typechecking.CanFilters | None = None,
        local_port: int = 0,
        local_host: str = "127.0.0.1",
        **kwargs: object,
    ) -> None:
        self._peer = parse_endpoint(channel)
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.bind((local_host, int(local_port)))
        self._sock.setblocking(False)
        self._seq = 0
        self._pending: list[can.Message] = []
        self.channel_info = f"sewt-udp {self._peer[0]}:{self._peer[1]}"
        super().__init__(channel=channel, can_filters=can_filters, **kwargs)

    @property
    def local_address(self) -> tuple[str, int]:
        host, port = self._sock.getsockname()
        return str(host), int(port)

    def _next_seq(self) -> int:
        seq = self._seq
        self._seq = (self._seq + 1) & 0xFF
        return seq

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        """One frame; while the socket's send buffer is full, wait up to `timeout` seconds
        (None: as long as it takes, 0: not at all), then raise can.CanOperationError."""
        self.send_batch([msg], timeout)

    def send_batch(self, messages: Iterable[can.Message], timeout: float | None = None) -> None:
        """Several frames in one datagram (as cannelloni batches them)."""
        self.send_raw(encode_datagram(messages, self._next_seq()), timeout)

    def send_raw(self, datagram: bytes, timeout: float | None = None) -> None:
        """Any bytes as one datagram (also for tests of the receiver's robustness)."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            try:
                self._sock.sendto(datagram, self._peer)
                return
            except BlockingIOError:
                pass  # send buffer full: wait for room, within the timeout
            except OSError as exc:
                raise can.CanOperationError(f"sewt-udp send to {self._peer}: {exc}") from exc
            wait = None if deadline is None else deadline - time.monotonic()
            if wait is not None and wait <= 0:
                raise can.CanOperationError(
                    f"sewt-udp send to {self._peer}: send buffer still full after {timeout} s")
            select.select([], [self._sock], [], wait)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        if self._pending:
            return self._pending.pop(0), False
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            wait = None if deadline is None else max(0.0, deadline - time.monotonic())
            ready, _, _ = select.select([self._sock], [], [], wait)
            if not ready:
                return None, False
            try:
                data = self._sock.recv(65536)
            except BlockingIOError:
                data = b""  # readable, then nothing (e.g. a datagram dropped for its checksum)
            frames = decode_datagram(data, time.time(), str(self.channel_info))
            if frames:
                self._pending.extend(frames[1:])
                return frames[0], False
            if deadline is not None and time.monotonic() >= deadline:
                return None, False

    def fileno(self) -> int:
        return self._sock.fileno()

    def shutdown(self) -> None:
        super().shutdown()
        self._sock.close()
