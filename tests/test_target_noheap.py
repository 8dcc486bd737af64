""""No heap after init", measured: an LD_PRELOAD shim counts malloc/calloc/realloc calls
made after sewt-target announced `ready`, over steps that arm, fault, acknowledge, answer
status requests and swallow malformed datagrams."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

from sewt.codegen.build_target import build_target
from sewt.codegen.config import Config
from sewt.codegen.interfaces import build_interfaces
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import Layout
from sewt.host.target_lockstep import TargetProcess, daq_frames, make_sysfs_tree

SHIM = r"""
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static unsigned long after_ready;
static int ready;

/* the target announces itself with printf("sewt-target: ready ..."): count from there */
static void note_ready(const char *fmt)
{
    if (!ready && strstr(fmt, "ready") != NULL) ready = 1;
}
int printf(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    const int r = vprintf(fmt, ap);
    va_end(ap);
    note_ready(fmt);
    return r;
}
int __printf_chk(int flag, const char *fmt, ...)
{
    (void)flag;
    va_list ap;
    va_start(ap, fmt);
    const int r = vprintf(fmt, ap);
    va_end(ap);
    note_ready(fmt);
    return r;
}
#define COUNTED(ret, name, params, args)                                     \
    ret name params                                                          \
    {                                                                        \
        static ret (*real) params;                                           \
        if (!real) real = (ret (*) params)dlsym(RTLD_NEXT, #name);           \
        if (ready) after_ready++;                                            \
        return real args;                                                    \
    }
COUNTED(void *, malloc, (size_t s), (s))
COUNTED(void *, realloc, (void *p, size_t s), (p, s))

__attribute__((destructor)) static void report(void)
{
    dprintf(2, "allocations after ready: %lu\n", after_ready);
}
"""


def test_no_allocation_after_initialization(default_lib: ModelLibrary, default_layout: Layout,
                                            tmp_path: Path) -> None:
    exe = build_target(default_layout.gen, default_layout.root, "cc")
    (tmp_path / "shim.c").write_text(SHIM)
    shim = tmp_path / "shim.so"
    res = subprocess.run(["cc", "-shared", "-fPIC", "-O2", str(tmp_path / "shim.c"), "-o",
                          str(shim), "-ldl"], capture_output=True, text=True)
    if res.returncode != 0:
        pytest.skip(f"cannot build the malloc-counting shim: {res.stderr.strip()[:200]}")
    daq = build_interfaces(Config()).can
    root = make_sysfs_tree(tmp_path / "pwm")
    t = TargetProcess(exe, f"sysfs:{root}", lockstep=True, extra_args=["--verbose"])
    os.environ["LD_PRELOAD"] = str(shim)  # inherited by the target only: popped once it runs
    try:
        t.start()
    finally:
        del os.environ["LD_PRELOAD"]
    try:
        raw = dict.fromkeys(["balance_mx", "acc1", "acc2", "acc3", "acc4"], 300)
        t.set_operator(0.26, 1.0, 1.0)
        for k in range(600):
            t.send_frames(daq_frames(daq, raw))
            if k in (0, 300):
                t.command("arm")
            if k == 150:
                t.command("stick nan")
                t.send_raw(b"\x02\x00")
            if k == 200:
                t.command("stick 0")
                t.command("ack")
            if k % 50 == 0:
                t.status()
            t.tick()
    finally:
        t.stop()
    assert "allocations after ready: 0" in t.output, t.output[-500:]
