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

/* calloc: dlsym itself callocs, so while the real one is being looked up a static buffer
 * serves (zeroed, never freed to the real allocator) */
static char boot_heap[8192];
static size_t boot_used;
static int looking_up;
void *calloc(size_t n, size_t size)
{
    static void *(*real)(size_t, size_t);
    if (!real) {
        if (looking_up) {
            void *p = boot_heap + boot_used;
            boot_used += (n * size + 15u) & ~(size_t)15u;
            return boot_used <= sizeof boot_heap ? p : NULL;
        }
        looking_up = 1;
        real = (void *(*)(size_t, size_t))dlsym(RTLD_NEXT, "calloc");
        looking_up = 0;
    }
    if (ready) after_ready++;
    return real(n, size);
}
void free(void *p)
{
    static void (*real)(void *);
    if ((char *)p >= boot_heap && (char *)p < boot_heap + sizeof boot_heap) return;
    if (!real) real = (void (*)(void *))dlsym(RTLD_NEXT, "free");
    real(p);
}

__attribute__((destructor)) static void report(void)
{
    dprintf(2, "allocations after ready: %lu\n", after_ready);
}
"""


CONTROL = r"""
#include <stdio.h>
#include <stdlib.h>
int main(void)
{
    printf("control: ready %d\n", 1); /* a format: the compiler keeps printf */
    fflush(stdout);
    void *volatile a = malloc(8), *volatile b = calloc(2, 8), *volatile c = realloc(NULL, 8);
    free(a);
    free(b);
    free(c);
    return 0;
}
"""


def _shim(tmp_path: Path) -> Path:
    (tmp_path / "shim.c").write_text(SHIM)
    shim = tmp_path / "shim.so"
    res = subprocess.run(["cc", "-shared", "-fPIC", "-O2", str(tmp_path / "shim.c"), "-o",
                          str(shim), "-ldl"], capture_output=True, text=True)
    if res.returncode != 0:
        pytest.skip(f"cannot build the malloc-counting shim: {res.stderr.strip()[:200]}")
    return shim


def test_the_shim_counts_malloc_calloc_and_realloc(tmp_path: Path) -> None:
    """The control: three allocations after `ready`, one of each kind, are three."""
    shim = _shim(tmp_path)
    (tmp_path / "control.c").write_text(CONTROL)
    subprocess.run(["cc", "-O0", str(tmp_path / "control.c"), "-o", str(tmp_path / "control")],
                   check=True)
    res = subprocess.run([str(tmp_path / "control")], capture_output=True, text=True,
                         env={**os.environ, "LD_PRELOAD": str(shim)}, timeout=30)
    assert "allocations after ready: 3" in res.stderr, res.stderr


def test_no_allocation_after_initialization(default_lib: ModelLibrary, default_layout: Layout,
                                            tmp_path: Path) -> None:
    exe = build_target(default_layout.gen, default_layout.root, "cc")
    shim = _shim(tmp_path)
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
