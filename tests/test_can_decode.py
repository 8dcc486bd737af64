"""The generated C CAN decoders against cantools' decode of the exported DBC, bit for bit.

Two layouts: the default one, and a deliberately awkward one that uses every byte order
and sign (Motorola and Intel, signed and unsigned, odd lengths, odd start bits, an extended
id, odd scales and offsets). Each message is decoded over random payloads and edge values
by a small C harness compiled with the pinned flags; raw counts must equal cantools'
unscaled decode and raw·scale + offset must equal cantools' scaled decode by bit pattern.
"""

from __future__ import annotations

import json
import struct
import subprocess
from pathlib import Path

import cantools
import numpy as np

from sewt.codegen.build import PINNED_CFLAGS
from sewt.codegen.chain import build_definitions
from sewt.codegen.config import Config
from sewt.codegen.generate import generate
from sewt.codegen.interfaces import CanDaq, build_interfaces
from sewt.codegen.interfaces.can_daq import LAYOUT_FORMAT
from sewt.codegen.interfaces.dbc import export_dbc
from sewt.codegen.interfaces.render import render_can

AWKWARD_LAYOUT = {
    "format": LAYOUT_FORMAT,
    "bitrate": 1_000_000,
    "messages": [
        {"name": "LAB_MIXED", "frame_id": 0x2A0, "dlc": 8, "rate_hz": 1000, "timeout_ms": 4,
         "signals": [
             {"channel": "balance_mx", "start_bit": 7, "length": 16,
              "byte_order": "big_endian", "signed": True, "dbc_name": "RollMoment"},
             {"channel": "acc1", "start_bit": 16, "length": 12,
              "byte_order": "little_endian", "signed": False},
             {"channel": "acc2", "start_bit": 37, "length": 13,
              "byte_order": "big_endian", "signed": False},
         ]},
        {"name": "LAB_EXT", "frame_id": 0x1ABCDEF, "extended": True, "dlc": 7,
         "rate_hz": 1000, "timeout_ms": 3,
         "signals": [
             {"channel": "acc3", "start_bit": 3, "length": 20,
              "byte_order": "little_endian", "signed": True},
             {"channel": "acc4", "start_bit": 31, "length": 9,
              "byte_order": "big_endian", "signed": True},
         ]},
    ],
}
AWKWARD_DAQ = {
    "balance_mx": {"scale": 0.1, "offset": -12.5, "raw_min": -30000, "raw_max": 30000},
    "acc1": {"scale": 1 / 3, "offset": 0.0, "raw_min": 0, "raw_max": 4095},
    "acc2": {"scale": 1.0, "offset": 0.0, "raw_min": 0, "raw_max": 8191},
    "acc3": {"scale": 0.0049, "offset": 7.25, "raw_min": -524288, "raw_max": 524287},
    "acc4": {"scale": -2.5e-3, "offset": 1e-7, "raw_min": -256, "raw_max": 255},
}

HARNESS = r"""
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "sewt_can_daq.h"

static size_t parse_hex(const char *hex, unsigned char *out)
{
    size_t n = 0;
    while (hex[0] && hex[1] && hex[0] != '\n') {
        unsigned v;
        sscanf(hex, "%2x", &v);
        out[n++] = (unsigned char)v;
        hex += 2;
    }
    return n;
}

int main(void)
{
    char line[512];
    static sewt_can_daq_rx_t rx;
    sewt_can_daq_initialize(&rx);
    while (fgets(line, sizeof line, stdin)) {
        unsigned char buf[64];
        if (line[0] == 'D') { /* D index size hex: unpack + decode */
            unsigned idx, size;
            char hex[200];
            sscanf(line + 2, "%u %u %199s", &idx, &size, hex);
            (void)parse_hex(hex, buf);
            switch (idx) {
%CASES%
            default: break;
            }
            printf("\n");
        } else if (line[0] == 'R') { /* R id ext hex: receive */
            unsigned long id;
            unsigned ext;
            char hex[200] = "";
            sscanf(line + 2, "%lx %u %199s", &id, &ext, hex);
            size_t n = strcmp(hex, "-") == 0 ? 0 : parse_hex(hex, buf);
            printf("%d\n", sewt_can_daq_receive(&rx, (uint32_t)id, ext != 0, buf, n));
        } else if (line[0] == 'S') { /* S: close a step, print means and flags */
            sewt_can_daq_step(&rx);
            sewt_model_in_t in;
            memset(&in, 0, sizeof in);
            sewt_can_daq_to_model_in(&rx, &in);
            printf("%a %a %a %a %a %d %d %u %u\n", in.balance_mx_raw, in.acc1_raw, in.acc2_raw,
                   in.acc3_raw, in.acc4_raw, sewt_can_daq_all_fresh(&rx),
                   sewt_can_daq_any_out_of_range(&rx), rx.unknown_id, rx.bad_dlc);
        }
        fflush(stdout);
    }
    return 0;
}
"""


def _cases(daq: CanDaq) -> str:
    out = []
    for i, m in enumerate(daq.messages):
        p = f"sewt_can_{m.c_name}"
        prints = "".join(
            f'                printf(" %lld %a", (long long)f.{s.channel}, '
            f"{p}_{s.channel}_decode(f.{s.channel}));\n"
            for s in m.signals
        )
        out.append(
            f"            case {i}: {{\n"
            f"                {p}_t f;\n"
            f'                printf("%d", {p}_unpack(&f, buf, size));\n'
            f"{prints}"
            f"                break;\n            }}\n"
        )
    return "".join(out)


def _build_harness(daq: CanDaq, cfg: Config, work: Path) -> Path:
    gen = work / "gen"
    generate(build_definitions(cfg), gen)  # sewt_model.h for the model-input mapping
    render_can(daq, cfg.timing.ts_s, gen)
    src = work / "harness.c"
    src.write_text(HARNESS.replace("%CASES%", _cases(daq)))
    exe = work / "harness"
    cmd = ["cc", *PINNED_CFLAGS, f"-I{gen}", str(src), str(gen / "sewt_can_daq.c"), "-o", str(exe)]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    return exe


def _awkward_config(tmp: Path) -> Config:
    layout = tmp / "lab_layout.json"
    layout.write_text(json.dumps(AWKWARD_LAYOUT))
    return Config.model_validate({"daq": {**AWKWARD_DAQ, "can_layout": str(layout)}})


def _payloads(db_msg: cantools.database.Message, n: int, rng: np.random.Generator) -> list[bytes]:
    """Random payloads, all-zero / all-one, and each signal at its field's extremes."""
    out = [bytes(rng.integers(0, 256, db_msg.length, dtype=np.uint8)) for _ in range(n)]
    out += [bytes(db_msg.length), b"\xff" * db_msg.length]
    for sig in db_msg.signals:
        lo = -(1 << (sig.length - 1)) if sig.is_signed else 0
        hi = (1 << (sig.length - 1)) - 1 if sig.is_signed else (1 << sig.length) - 1
        for value in {lo, hi, 0, min(max(-1, lo), hi), 1}:
            values = {s.name: 0 for s in db_msg.signals}
            values[sig.name] = value
            base = db_msg.encode(values, scaling=False, strict=False)
            out.append(base)
            # the same value with every other bit of the frame random
            ones = {s.name: 0 for s in db_msg.signals}
            ones[sig.name] = -1 if sig.is_signed else hi
            mask = db_msg.encode(ones, scaling=False, strict=False)
            noise = rng.integers(0, 256, db_msg.length, dtype=np.uint8)
            out.append(bytes((a & m) | (int(b) & ~m & 0xFF)
                             for a, b, m in zip(base, noise, mask, strict=True)))
    return out


def _bits(x: float) -> int:
    return int(struct.unpack("<q", struct.pack("<d", x))[0])


def _check_bit_exact(daq: CanDaq, cfg: Config, tmp: Path, n_random: int) -> int:
    exe = _build_harness(daq, cfg, tmp)
    dbc = tmp / "daq.dbc"
    export_dbc(daq, dbc)
    db = cantools.database.load_file(str(dbc))
    rng = np.random.default_rng(20261212)
    lines, expected = [], []
    for i, m in enumerate(daq.messages):
        db_msg = db.get_message_by_frame_id(m.frame_id)
        assert db_msg.is_extended_frame == m.extended
        for payload in _payloads(db_msg, n_random, rng):
            lines.append(f"D {i} {len(payload)} {payload.hex()}")
            raw = db_msg.decode(payload, decode_choices=False, scaling=False)
            phys = db_msg.decode(payload, decode_choices=False, scaling=True)
            expected.append([(s.name, int(raw[s.name]), float(phys[s.name])) for s in m.signals])
    res = subprocess.run([str(exe)], input="\n".join(lines) + "\n", capture_output=True,
                         text=True, check=True)
    got = res.stdout.splitlines()
    assert len(got) == len(expected)
    for line, exp, cmd in zip(got, expected, lines, strict=True):
        parts = line.split()
        assert parts[0] == "0", cmd
        for k, (name, raw, phys) in enumerate(exp):
            c_raw, c_phys = int(parts[1 + 2 * k]), float.fromhex(parts[2 + 2 * k])
            assert c_raw == raw, f"{cmd}: {name} raw {c_raw} != cantools {raw}"
            assert _bits(c_phys) == _bits(phys), f"{cmd}: {name} {c_phys!r} != {phys!r}"
    return len(got)


def test_default_layout_decodes_bit_exact_with_cantools(tmp_path: Path) -> None:
    cfg = Config()
    n = _check_bit_exact(build_interfaces(cfg).can, cfg, tmp_path, 3000)
    assert n > 6000


def test_every_byte_order_and_sign_decodes_bit_exact(tmp_path: Path) -> None:
    cfg = _awkward_config(tmp_path)
    daq = build_interfaces(cfg).can
    used = {(s.byte_order, s.signed) for s in daq.signals()}
    assert used == {("little_endian", True), ("little_endian", False),
                    ("big_endian", True), ("big_endian", False)}
    assert any(m.extended for m in daq.messages)
    _check_bit_exact(daq, cfg, tmp_path, 3000)


def test_short_buffer_is_einval_and_nothing_else(tmp_path: Path) -> None:
    cfg = Config()
    daq = build_interfaces(cfg).can
    exe = _build_harness(daq, cfg, tmp_path)
    lines = [f"D {i} {m.dlc - 1} {'00' * m.dlc}" for i, m in enumerate(daq.messages)]
    res = subprocess.run([str(exe)], input="\n".join(lines) + "\n", capture_output=True,
                         text=True, check=True)
    assert [ln.split()[0] for ln in res.stdout.splitlines()] == ["-22"] * len(daq.messages)


def _frame_hex(db: cantools.database.Database, name: str, values: dict[str, int]) -> str:
    return db.get_message_by_name(name).encode(values, scaling=False).hex()


def test_step_uses_mean_of_samples_holds_and_times_out(tmp_path: Path) -> None:
    cfg = Config()
    daq = build_interfaces(cfg).can
    exe = _build_harness(daq, cfg, tmp_path)
    from sewt.codegen.interfaces.dbc import to_cantools

    db = to_cantools(daq)
    bal, acc = daq.messages
    zero_acc = {f"acc{i}": 0 for i in range(1, 5)}
    script = [
        "S",  # nothing heard yet: stale
        f"R {bal.frame_id:x} 0 {_frame_hex(db, bal.name, {'balance_mx': 10})}",
        f"R {bal.frame_id:x} 0 {_frame_hex(db, bal.name, {'balance_mx': 11})}",
        f"R {bal.frame_id:x} 0 {_frame_hex(db, bal.name, {'balance_mx': -30})}",
        f"R {acc.frame_id:x} 0 {_frame_hex(db, acc.name, {**zero_acc, 'acc3': 7})}",
        "S",  # mean (10 + 11 - 30) / 3 = -3, acc3 = 7
        "S",  # nothing new: held
        f"R {acc.frame_id:x} 0 {'00' * 7}",  # wrong DLC: counted, ignored
        f"R 7ff 0 {'00' * 8}",  # unknown id
        f"R {bal.frame_id:x} 1 {'00' * 2}",  # right id, but extended: another frame
        *["S"] * 5,
    ]
    res = subprocess.run([str(exe)], input="\n".join(script) + "\n", capture_output=True,
                         text=True, check=True)
    out = res.stdout.splitlines()
    steps = [ln.split() for ln in out if len(ln.split()) == 9]
    rcs = [int(ln) for ln in out if len(ln.split()) == 1]
    assert rcs == [0, 0, 0, 0, -22, -2, -2]
    first, mean, held = steps[0], steps[1], steps[2]
    assert first[5] == "0"  # not fresh before any frame
    assert float.fromhex(mean[0]) == -3.0 and float.fromhex(mean[3]) == 7.0
    assert mean[5] == "1"
    assert held[:5] == mean[:5] and held[5] == "1"
    # balance timeout is 5 ms = 5 steps: fresh while age < 5, stale from the 5th empty step
    freshness = [s[5] for s in steps[2:]]
    assert freshness == ["1", "1", "1", "1", "0", "0"]
    assert steps[-1][7:] == ["2", "1"]  # unknown ids, bad DLC


def test_harness_compiles_with_pinned_flags(tmp_path: Path) -> None:
    assert "-ffp-contract=off" in PINNED_CFLAGS
    assert _build_harness(build_interfaces(Config()).can, Config(), tmp_path).is_file()
