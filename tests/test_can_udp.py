"""The `sewt-udp` python-can interface: registered by entry point, cannelloni wire format."""

from __future__ import annotations

import contextlib
import socket
import struct
from collections.abc import Iterator

import can
import pytest

from sewt.host.can_udp import UdpCanBus, decode_datagram, encode_datagram


@pytest.fixture
def pair() -> Iterator[tuple[can.BusABC, can.BusABC]]:
    rx = can.Bus(interface="sewt-udp", channel="127.0.0.1:9")  # receives on an ephemeral port
    assert isinstance(rx, UdpCanBus)
    port = rx.local_address[1]
    tx = can.Bus(interface="sewt-udp", channel=f"127.0.0.1:{port}")
    yield tx, rx
    tx.shutdown()
    rx.shutdown()


def test_entry_point_makes_can_bus_work(pair: tuple[can.BusABC, can.BusABC]) -> None:
    tx, rx = pair
    sent = [
        can.Message(arbitration_id=0x100, data=b"\x01\x02", is_extended_id=False),
        can.Message(arbitration_id=0x1ABCDEF, data=bytes(range(8)), is_extended_id=True),
        can.Message(arbitration_id=0x7FF, is_remote_frame=True, dlc=4, is_extended_id=False),
        can.Message(arbitration_id=0x123, data=bytes(range(12)), is_fd=True,
                    bitrate_switch=True, is_extended_id=False),
    ]
    for m in sent:
        tx.send(m)
    got = [rx.recv(2.0) for _ in sent]
    for s, g in zip(sent, got, strict=True):
        assert g is not None
        assert (g.arbitration_id, g.is_extended_id, g.is_remote_frame, g.is_fd) == (
            s.arbitration_id, s.is_extended_id, s.is_remote_frame, s.is_fd)
        assert bytes(g.data) == bytes(s.data)
    assert got[2].dlc == 4 and got[3].bitrate_switch


def test_wire_format_is_cannelloni_v2() -> None:
    msg = can.Message(arbitration_id=0x101, data=b"\xaa\xbb\xcc", is_extended_id=False)
    ext = can.Message(arbitration_id=0x1234567, data=b"", is_extended_id=True)
    data = encode_datagram([msg, ext], seq=7)
    assert data == (struct.pack(">BBBH", 2, 0, 7, 2)
                    + struct.pack(">IB", 0x101, 3) + b"\xaa\xbb\xcc"
                    + struct.pack(">IB", 0x80000000 | 0x1234567, 0))
    back = decode_datagram(data, 0.0, "x")
    assert [m.arbitration_id for m in back] == [0x101, 0x1234567]


@pytest.mark.parametrize("bad", [
    b"",  # empty
    b"\x02\x00\x01",  # shorter than the header
    struct.pack(">BBBH", 1, 0, 0, 1) + struct.pack(">IB", 0x100, 0),  # version 1
    struct.pack(">BBBH", 2, 1, 0, 1) + struct.pack(">IB", 0x100, 0),  # ACK, not DATA
    struct.pack(">BBBH", 2, 0, 0, 2) + struct.pack(">IB", 0x100, 0),  # count says 2, has 1
    struct.pack(">BBBH", 2, 0, 0, 1) + struct.pack(">IB", 0x100, 8) + b"\x00",  # truncated
    struct.pack(">BBBH", 2, 0, 0, 1) + struct.pack(">IB", 0x100, 9) + bytes(9),  # len > 8
    struct.pack(">BBBH", 2, 0, 0, 1) + struct.pack(">IB", 0x100, 0) + b"extra",  # trailing
])
def test_malformed_datagrams_yield_no_frames(bad: bytes) -> None:
    assert decode_datagram(bad, 0.0, "x") == []


def test_malformed_datagram_on_the_wire_is_skipped(pair: tuple[can.BusABC, can.BusABC]) -> None:
    tx, rx = pair
    assert isinstance(rx, UdpCanBus)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.sendto(b"\x02\x00", rx.local_address)
    tx.send(can.Message(arbitration_id=0x42, data=b"\x01", is_extended_id=False))
    got = rx.recv(2.0)
    assert got is not None and got.arbitration_id == 0x42
    assert rx.recv(0.05) is None


class _UnixDatagramSocket:
    """The bus's socket replaced by one end of an AF_UNIX datagram pair: unlike UDP on
    loopback (which drops instead), its kernel queue fills and sendto gets a real EAGAIN."""

    def __init__(self, sock: socket.socket) -> None:
        self.sock = sock

    def sendto(self, data: bytes, _addr: object) -> int:
        return self.sock.send(data)

    def fileno(self) -> int:
        return self.sock.fileno()

    def close(self) -> None:
        self.sock.close()


def test_send_waits_its_timeout_for_a_full_buffer_then_raises() -> None:
    bus = can.Bus(interface="sewt-udp", channel="127.0.0.1:9")
    assert isinstance(bus, UdpCanBus)
    mine, peer = socket.socketpair(socket.AF_UNIX, socket.SOCK_DGRAM)
    mine.setblocking(False)
    udp, bus._sock = bus._sock, _UnixDatagramSocket(mine)  # type: ignore[assignment]
    msg = can.Message(arbitration_id=0x100, data=bytes(8), is_extended_id=False)
    try:
        sent = 0
        with pytest.raises(can.CanOperationError, match=r"send buffer still full after 0\.05 s"):
            for _ in range(100_000):  # the peer never reads: the queue fills
                bus.send(msg, timeout=0.05)
                sent += 1
        assert sent > 0
        # room again (the peer reads its queue): a send with a timeout waits for it
        import threading

        def drain() -> None:
            peer.setblocking(False)
            with contextlib.suppress(BlockingIOError):
                while True:
                    peer.recv(100)

        drainer = threading.Timer(0.05, drain)
        drainer.start()
        bus.send(msg, timeout=30.0)
        drainer.join()  # before the finally closes the peer it reads from
    finally:
        bus.shutdown()
        udp.close()
        peer.close()


class _DrainedAfterSelect:
    """Readable for select, then empty for recv: another reader on the same socket took the
    datagram in between (what Linux also does with a UDP datagram whose checksum fails)."""

    def __init__(self, sock: socket.socket, thief: socket.socket) -> None:
        self.sock, self.thief, self.stolen = sock, thief, 0

    def fileno(self) -> int:
        return self.sock.fileno()

    def recv(self, size: int) -> bytes:
        if self.stolen == 0:
            self.thief.recv(size)
            self.stolen += 1
        return self.sock.recv(size)

    def close(self) -> None:
        self.sock.close()


def test_a_spurious_eagain_after_select_is_not_an_error(
    pair: tuple[can.BusABC, can.BusABC],
) -> None:
    tx, rx = pair
    assert isinstance(rx, UdpCanBus)
    real = rx._sock
    thief = real.dup()
    rx._sock = _DrainedAfterSelect(real, thief)  # type: ignore[assignment]
    try:
        tx.send(can.Message(arbitration_id=0x42, data=b"\x01", is_extended_id=False))
        assert rx.recv(0.2) is None  # the only datagram was taken: a timeout, no exception
        assert rx._sock.stolen == 1
        tx.send(can.Message(arbitration_id=0x43, data=b"\x02", is_extended_id=False))
        got = rx.recv(2.0)
        assert got is not None and got.arbitration_id == 0x43
    finally:
        rx._sock = real
        thief.close()
