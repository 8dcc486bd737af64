"""The hand-written flap limiter and supervisor compiled with the pinned flags into a small
library, driven through cffi (tests/test_properties.py, tests/test_supervisor.py)."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path
from typing import Any

import cffi

from sewt.codegen.build import PINNED_CFLAGS
from sewt.paths import TARGET_C


def _declarations(header: Path) -> str:
    """The header without preprocessor lines and comments: what cffi's cdef can parse."""
    text = re.sub(r"/\*.*?\*/", "", header.read_text(), flags=re.S)
    lines = [ln for ln in text.splitlines() if not ln.lstrip().startswith("#")]
    return "\n".join(lines).replace("FLAP_LIMITS_N", "4")


def build(out_dir: Path) -> tuple[cffi.FFI, Any]:
    out = out_dir / "libsupervisor.so"
    sources = [TARGET_C / "flap_limits.c", TARGET_C / "supervisor.c"]
    subprocess.run(["cc", *PINNED_CFLAGS, "-D_POSIX_C_SOURCE=200809L", "-fPIC", "-shared",
                    *map(str, sources), "-o", str(out), "-lm"], check=True, timeout=120)
    ffi = cffi.FFI()
    ffi.cdef(_declarations(TARGET_C / "flap_limits.h"))
    ffi.cdef(_declarations(TARGET_C / "supervisor.h"))
    return ffi, ffi.dlopen(str(out))
