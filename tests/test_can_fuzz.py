"""A short libFuzzer run over everything a hostile network can reach on the target: the
cannelloni datagram parser, the generated DAQ decoders and the command parser, under
AddressSanitizer and UBSan. Malformed input must be counted and dropped, never crash."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from sewt.codegen.chain import build_definitions
from sewt.codegen.config import Config
from sewt.codegen.generate import generate
from sewt.paths import TARGET_C

FUZZ = r"""
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "cannelloni.h"
#include "cmd_port.h"
#include "sewt_can_daq.h"

static sewt_can_daq_rx_t rx;

static void sink(void *ctx, const can_frame_t *f)
{
    (void)ctx;
    (void)sewt_can_daq_receive(&rx, f->id, f->extended, f->data, f->len);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int initialized = 0;
    if (!initialized) {
        sewt_can_daq_initialize(&rx);
        initialized = 1;
    }
    cannelloni_counters_t c;
    memset(&c, 0, sizeof c);
    (void)cannelloni_parse(data, size, sink, NULL, &c);
    sewt_can_daq_step(&rx);
    cmd_t cmd;
    (void)cmd_parse((const char *)data, size, &cmd);
    /* the encoder must agree with the parser on what it produces */
    can_frame_t frames[4];
    memset(frames, 0, sizeof frames);
    for (size_t i = 0; i < 4 && 6 * i + 5 < size; ++i) {
        frames[i].id = ((uint32_t)data[6 * i] << 8 | data[6 * i + 1]) & 0x7FFu;
        frames[i].len = data[6 * i + 2] % 9u;
        memcpy(frames[i].data, data + 6 * i + 3, 3);
    }
    uint8_t buf[128];
    const size_t n = cannelloni_encode(frames, 4, 0, buf, sizeof buf);
    memset(&c, 0, sizeof c);
    if (n == 0 || cannelloni_parse(buf, n, sink, NULL, &c) != 4) {
        __builtin_trap();
    }
    return 0;
}
"""


@pytest.mark.skipif(shutil.which("clang") is None, reason="needs clang with libFuzzer")
def test_network_facing_parsers_survive_fuzzing(tmp_path: Path) -> None:
    gen = tmp_path / "gen"
    generate(build_definitions(Config()), gen)
    src = tmp_path / "fuzz.c"
    src.write_text(FUZZ)
    exe = tmp_path / "fuzz"
    cmd = ["clang", "-g", "-O1", "-fsanitize=fuzzer,address,undefined",
           "-fno-sanitize-recover=all", "-D_POSIX_C_SOURCE=200809L", "-D_DEFAULT_SOURCE",
           f"-I{gen}", f"-I{TARGET_C}", str(src), str(TARGET_C / "cannelloni.c"),
           str(TARGET_C / "cmd_port.c"), str(TARGET_C / "net_util.c"),
           str(gen / "sewt_can_daq.c"), "-o", str(exe)]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0 and "fuzzer" in res.stderr and "cannot find" in res.stderr:
        pytest.skip("clang without the libFuzzer runtime (libclang-rt-14-dev)")
    assert res.returncode == 0, res.stderr
    corpus = tmp_path / "corpus"
    corpus.mkdir()
    (corpus / "good").write_bytes(bytes([2, 0, 0, 0, 1, 0, 0, 1, 0, 2, 0x10, 0x00]))
    (corpus / "cmd").write_bytes(b"stick 0x1.0c152382d7365p-2")
    run = subprocess.run([str(exe), "-runs=200000", "-max_len=256", "-seed=1", str(corpus)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr[-3000:]
