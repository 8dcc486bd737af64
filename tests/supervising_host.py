"""A minimal supervising host for tests against a real target: a keyed XCP session (CONNECT,
seed & key for CAL/PAG, one key command per datagram) that sends the authenticated heartbeat
every `period_s` from a thread, as `sewt supervise` does (docs/xcp.md). The target arms only
while such a session is fresh."""

from __future__ import annotations

import socket
import struct
import threading

from sewt.host.xcp_client import USER_HEARTBEAT, auth_packet, key_from_seed, session_key


def _send(sock: socket.socket, packet: bytes) -> None:
    sock.send(struct.pack("<HH", len(packet), 0) + packet)


class SupervisingHost:
    def __init__(self, port: int, secret: bytes, period_s: float = 0.01) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.connect(("127.0.0.1", port))
        self.sock.settimeout(2.0)
        self.period_s = period_s
        self.counter = 0
        self._stop = threading.Event()
        self._beat = threading.Thread(target=self._run, daemon=True)
        _send(self.sock, b"\xff\x00")  # CONNECT
        assert self.sock.recv(256)[4:5] == b"\xff"
        _send(self.sock, b"\xf8\x00\x01")  # GET_SEED, CAL/PAG
        res = self.sock.recv(256)[4:]
        assert res[0] == 0xFF, res.hex()
        seed = res[2:2 + res[1]]
        _send(self.sock, bytes([0xF7, 32]) + key_from_seed(secret, seed))  # UNLOCK
        assert self.sock.recv(256)[4:5] == b"\xff"
        self.key = session_key(secret, seed)
        self.sock.setblocking(False)  # answers are not read from here on

    def heartbeat(self) -> None:
        self.counter += 1
        _send(self.sock, auth_packet(self.key, USER_HEARTBEAT, b"\x00\x00", self.counter))

    def _run(self) -> None:
        while not self._stop.wait(self.period_s):
            self.heartbeat()

    def __enter__(self) -> SupervisingHost:
        self.heartbeat()
        self._beat.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._beat.join()
        self.sock.close()
