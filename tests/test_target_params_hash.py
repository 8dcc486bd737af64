"""The target hashes its live parameters exactly as the manifest does: Python's float.hex()
spelling, re-implemented in C, must agree for every kind of double."""

from __future__ import annotations

import hashlib
import struct
import subprocess
from pathlib import Path

import numpy as np

from sewt.codegen.build import PINNED_CFLAGS
from sewt.paths import TARGET_C

HARNESS = r"""
#include <stdio.h>
#include <stdint.h>
#include <string.h>
#include "params_hash.h"

int main(void)
{
    unsigned long long bits;
    const char *names[1] = {"p"};
    while (scanf("%llx", &bits) == 1) {
        double v;
        uint64_t b = (uint64_t)bits;
        memcpy(&v, &b, sizeof v);
        char text[64], hex[65];
        params_hash_python_hex(v, text, sizeof text);
        params_hash_compute(names, &v, 1, hex);
        printf("%s %s\n", text, hex);
    }
    return 0;
}
"""


def test_c_float_hex_and_hash_match_python(tmp_path: Path) -> None:
    src = tmp_path / "h.c"
    src.write_text(HARNESS)
    exe = tmp_path / "h"
    subprocess.run(["cc", *PINNED_CFLAGS, f"-I{TARGET_C}", f"-I{TARGET_C / 'xcp'}", str(src),
                    str(TARGET_C / "params_hash.c"), str(TARGET_C / "xcp" / "xcp_hmac_sha256.c"),
                    "-o", str(exe)], check=True)
    rng = np.random.default_rng(7)
    values = [0.0, -0.0, 1.0, -1.0, 0.005, 5e-324, -5e-324, 2.2250738585072009e-308,
              2.2250738585072014e-308, 1.7976931348623157e308, float("inf"), float("-inf"),
              0.1, 760000.0, 509295.8, 1e-300, 3.0]
    values += list(rng.standard_normal(500) * 10.0 ** rng.integers(-300, 300, 500))
    bits = [struct.unpack("<Q", struct.pack("<d", v))[0] for v in values]
    bits += [int(b) for b in rng.integers(0, 2**63, 500, dtype=np.uint64)]  # any pattern
    out = subprocess.run([str(exe)], input="\n".join(f"{b:x}" for b in bits), text=True,
                         capture_output=True, check=True).stdout.splitlines()
    assert len(out) == len(bits)
    for b, line in zip(bits, out, strict=True):
        v = struct.unpack("<d", struct.pack("<Q", b))[0]
        if v != v:
            continue  # NaN: a parameter can never be NaN (bounds), and Python says 'nan'
        text, digest = line.split()
        assert text == v.hex(), (b, text, v.hex())
        assert digest == hashlib.sha256(f"p={v.hex()}".encode()).hexdigest()
