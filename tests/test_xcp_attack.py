"""Attacks on a live `sewt-target --xcp` from the lab network, real processes on loopback.

Issue 9: the DAQ setup sequence that overflowed the DTO buffer (select a small list, fill it
after the select, start it with START_STOP_SYNCH) is sent as raw XCP on UDP, without and with
the key, to the normal build and to an AddressSanitizer/UBSan build of the target. It must be
refused while the loop goes on: PWM datagrams keep coming with consecutive step numbers and
the status port still answers. No timing is asserted: a socket timeout only turns "nothing
came" into a failure.
"""

from __future__ import annotations

import itertools
import shutil
import socket
import struct
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from test_xcp_unit import issue9_sequence

from sewt.codegen.build_target import build_target
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import Layout
from sewt.host.target_lockstep import TargetProcess, free_udp_port, parse_pwm_datagram
from sewt.host.xcp_client import A2l, key_from_seed

SECRET = bytes(range(0x40, 0x60))  # 32 bytes
RES_CAL_PAG, RES_DAQ = 0x01, 0x04
ERR_DAQ_ACTIVE, ERR_ACCESS_LOCKED = 0x11, 0x25
PWM_STEPS = 300  # datagrams watched after each attack (0.3 s at 1 kHz)


@pytest.fixture(scope="module")
def exe(default_lib: ModelLibrary, default_layout: Layout) -> Path:
    return build_target(default_layout.gen, default_layout.root, "cc")


@pytest.fixture(scope="module")
def asan_exe(
    default_lib: ModelLibrary, default_layout: Layout, tmp_path_factory: pytest.TempPathFactory
) -> Path:
    """sewt-target itself, every runtime and XCP file, with ASan + UBSan (reports fatal):
    the target's own build plan (codegen/toolchain.py), sanitizer flags added."""
    import dataclasses

    from sewt.codegen import toolchain
    from sewt.codegen.build_target import _render_bounds, target_plan

    if shutil.which("clang") is None:
        pytest.skip("needs clang")
    out = tmp_path_factory.mktemp("asan_target")
    gen = default_layout.gen
    san = ("-fsanitize=address,undefined", "-fno-sanitize-recover=all",
           "-fno-omit-frame-pointer")
    plan = target_plan(gen, out, "clang", _render_bounds(gen, out))
    plan = dataclasses.replace(
        plan,
        units=tuple(dataclasses.replace(u, flags=(*u.flags, *san)) for u in plan.units),
        link_flags=(*plan.link_flags, *san),
    )
    return toolchain.execute(plan)


def _target_symbol(exe: Path) -> tuple[int, int]:
    """Address and size of the runtime's `target` struct: a readable region of any size."""
    from elftools.elf.elffile import ELFFile

    with exe.open("rb") as fh:
        symtab = ELFFile(fh).get_section_by_name(".symtab")
        (sym,) = [s for s in symtab.iter_symbols() if s.name == "target"]
        return int(sym["st_value"]), int(sym["st_size"])


def _readable_span(a2l: A2l, size: int) -> int:
    """The start of the first run of back-to-back measurements `size` bytes long: memory the
    target lets any master read (only pointer-free regions are registered)."""
    spans: list[list[int]] = []
    for sig in sorted((s for s in a2l.signals.values() if s.kind == "MEASUREMENT"),
                      key=lambda s: s.address):
        if spans and sig.address <= spans[-1][1]:
            spans[-1][1] = max(spans[-1][1], sig.address + sig.size)
        else:
            spans.append([sig.address, sig.address + sig.size])
    return next(lo for lo, hi in spans if hi - lo >= size)


@dataclass
class LiveTarget:
    """A free-running target with UDP PWM to `pwm` and XCP on `xcp_port`."""

    proc: TargetProcess
    pwm: socket.socket
    master: socket.socket
    xcp_port: int
    small: int  # tm.step_counter (4 bytes)
    big: int  # start of a readable span of at least 248 bytes (the model's states)
    dtos: list[bytes] = field(default_factory=list)

    def xcp(self, packet: bytes) -> bytes:
        """One command, its response (DTOs that arrive meanwhile are kept in self.dtos)."""
        self.master.sendto(struct.pack("<HH", len(packet), 0) + packet, ("127.0.0.1",
                                                                         self.xcp_port))
        while True:
            data = self.master.recv(2048)[4:]
            if data[0] in (0xFF, 0xFE):
                return data
            self.dtos.append(data)

    def unlock(self, resource: int) -> None:
        seed = self.xcp(bytes([0xF8, 0x00, resource]))
        assert seed[0] == 0xFF, seed.hex()
        if seed[1] == 0:
            return  # not protected
        key = key_from_seed(SECRET, seed[2:34])
        assert self.xcp(bytes([0xF7, len(key)]) + key)[0] == 0xFF

    def pwm_steps(self, n: int) -> list[int]:
        """The step numbers of the next n PWM datagrams (what queued meanwhile is dropped
        here, so a full socket buffer cannot pass for a lost step)."""
        self.pwm.setblocking(False)
        try:
            while True:
                self.pwm.recv(64)
        except BlockingIOError:
            pass
        finally:
            self.pwm.settimeout(5.0)
        return [parse_pwm_datagram(self.pwm.recv(64)).step for _ in range(n)]

    def drain_dtos(self) -> None:
        """Collect every DTO already on the master's socket."""
        self.master.setblocking(False)
        try:
            while True:
                self.dtos.append(self.master.recv(2048)[4:])
        except BlockingIOError:
            pass
        finally:
            self.master.settimeout(5.0)


@pytest.fixture(params=["cc", "asan"])
def live(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[LiveTarget]:
    binary = request.getfixturevalue("exe" if request.param == "cc" else "asan_exe")
    key = tmp_path / "xcp.key"
    key.write_text(SECRET.hex())
    # tm.step_counter by its offset in the target struct (the A2L is the normal build's)
    exe = request.getfixturevalue("exe")
    # addresses relative to `target` (the ASan build lays it out elsewhere, not differently)
    a2l, base = A2l.load(exe.parent / "sewt-target.a2l"), _target_symbol(exe)[0]
    offset = a2l["tm.step_counter"].address - base
    big_offset = _readable_span(a2l, 248) - base
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as pwm, \
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as master:
        pwm.bind(("127.0.0.1", 0))
        pwm.settimeout(5.0)
        master.settimeout(5.0)
        xcp_port = free_udp_port()
        args = ["--xcp", f"127.0.0.1:{xcp_port}", "--key", str(key), "--no-rt",
                "--overrun-limit", "0"]
        small = _target_symbol(binary)[0] + offset
        big = _target_symbol(binary)[0] + big_offset
        t = TargetProcess(binary, f"udp:127.0.0.1:{pwm.getsockname()[1]}", lockstep=False,
                          extra_args=args)
        with t:
            yield LiveTarget(t, pwm, master, xcp_port, small, big)
        out = t.output
    assert "Sanitizer" not in out and "runtime error" not in out, out[-3000:]


def _consecutive(steps: list[int]) -> bool:
    return all(b == a + 1 for a, b in itertools.pairwise(steps))


def _attack(t: LiveTarget) -> list[bytes]:
    """Issue 9's sequence, one command per datagram; the answers."""
    return [t.xcp(p) for p in issue9_sequence(t.small, t.big)]


def test_issue9_sequence_without_the_key_is_refused_and_the_loop_goes_on(
        live: LiveTarget) -> None:
    before = live.pwm_steps(PWM_STEPS)
    answers = _attack(live)
    assert answers[0][0] == 0xFF  # CONNECT is open to anyone
    assert answers[1:] == [bytes([0xFE, ERR_ACCESS_LOCKED])] * (len(answers) - 1)
    after = live.pwm_steps(PWM_STEPS)
    assert _consecutive(before) and _consecutive(after) and after[0] > before[-1]
    status = live.proc.status()
    assert int(status["step"]) > after[-1] - PWM_STEPS and status["xcp_connected"] == "1"
    live.drain_dtos()
    assert live.dtos == []


def _frames(packets: list[bytes]) -> bytes:
    return b"".join(struct.pack("<HH", len(p), 0) + p for p in packets)


def test_a_blind_sender_gets_one_answer_a_datagram_and_no_dto(live: LiveTarget) -> None:
    """Issue 10 item 16 (reflection): a CONNECT with a whole DAQ setup packed behind it, then
    a datagram of 200 packed 248-byte UPLOADs, sent blind (a spoofed source never sees the
    answers). Without the key the target answers the first message of each datagram only
    and sends no DTO, while the loop runs on."""
    seq = issue9_sequence(live.small, live.small)
    live.master.sendto(_frames([*seq[:9], seq[-1]]), ("127.0.0.1", live.xcp_port))
    upload = bytes([0xF4, 248, 0, 0]) + struct.pack("<I", live.big)
    live.master.sendto(_frames([upload] * 200), ("127.0.0.1", live.xcp_port))
    steps = live.pwm_steps(PWM_STEPS)
    assert _consecutive(steps)
    answers = []
    live.master.setblocking(False)
    try:
        while True:
            answers.append(live.master.recv(2048)[4:])
    except BlockingIOError:
        pass
    assert [a[0] for a in answers] == [0xFF, 0xFF]  # CONNECT, the first UPLOAD; no DTO
    assert len(answers[1]) == 1 + 248


def test_issue9_sequence_with_the_key_is_refused_and_the_loop_goes_on(
        live: LiveTarget) -> None:
    """Memory safety does not depend on seed & key: an authenticated master that sends the
    same sequence gets every write after the select refused, and a 9-byte DTO stream."""
    answers = [live.xcp(b"\xff\x00")]
    live.unlock(RES_CAL_PAG)
    live.unlock(RES_DAQ)
    answers += [live.xcp(p) for p in issue9_sequence(live.small, live.big)[1:]]
    assert answers[1:10] == [b"\xff"] * 7 + [b"\xff\x00", b"\xff"]
    assert answers[10:29] == [bytes([0xFE, ERR_DAQ_ACTIVE])] * 19
    assert answers[29] == b"\xff"
    steps = live.pwm_steps(PWM_STEPS)
    assert _consecutive(steps)
    live.drain_dtos()
    assert live.dtos and {len(d) for d in live.dtos} == {1 + 4 + 4}
    counters = [struct.unpack("<I", d[5:9])[0] for d in live.dtos]
    assert counters == sorted(counters) and counters[-1] > counters[0]
    assert live.proc.status()["state"] == "DISARMED"
