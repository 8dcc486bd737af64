"""The free run's schedule asks for a 1 ns timer slack (target_c/rt_loop.c): a normal task's
absolute sleeps would otherwise end up to 50 us late (the kernel's default slack)."""

from __future__ import annotations

import platform
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from sewt.codegen.build import PINNED_CFLAGS
from sewt.paths import TARGET_C

pytestmark = pytest.mark.skipif(platform.system() != "Linux", reason="PR_SET_TIMERSLACK is Linux")


def test_the_schedule_sets_a_1ns_timer_slack(tmp_path: Path) -> None:
    lib = tmp_path / "librt_loop.so"
    subprocess.run(["cc", *PINNED_CFLAGS, "-D_POSIX_C_SOURCE=200809L", "-D_DEFAULT_SOURCE",
                    "-fPIC", "-shared", str(TARGET_C / "rt_loop.c"), str(TARGET_C / "rt_clock.c"),
                    "-o", str(lib)], check=True, timeout=120)
    # in a child: the slack is a property of the calling process
    script = textwrap.dedent(f"""
        import ctypes
        libc = ctypes.CDLL(None)
        PR_GET_TIMERSLACK = 30
        before = libc.prctl(PR_GET_TIMERSLACK, 0, 0, 0, 0)
        rt = ctypes.CDLL({str(lib)!r})
        buf = ctypes.create_string_buffer(256)
        rt.rt_schedule_initialize(buf, ctypes.c_int64(1000000), ctypes.c_int64(0))
        print(before, libc.prctl(PR_GET_TIMERSLACK, 0, 0, 0, 0))
    """)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         check=True, timeout=60).stdout.split()
    before, after = int(out[0]), int(out[1])
    assert (before, after) != (1, 1)  # it was not 1 already (the default is 50,000 ns)
    assert after == 1
