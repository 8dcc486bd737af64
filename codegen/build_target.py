"""Compile `sewt-target`: the hand-written runtime (target_c/) around the generated model.

Same pinned flags and compiler invocation as the shared library (codegen/toolchain.py),
so the executable computes bit for bit what the library computes; the runtime adds only
the POSIX feature macros it needs for clocks and sockets. Only the generated files the
target uses are compiled: the chained model, the PWM map and the interface code (CAN
decoders, PWM table, parameter names), plus the XCP slave (target_c/xcp/) and the bounds
tables rendered from the manifest (codegen/xcp_bounds.py).

The executable is non-PIE (`-fno-pie` / `-no-pie`) and carries DWARF (`-g`): XCP addresses
are the absolute addresses of the symbols, and the A2L written next to it
(`sewt-target.a2l`, codegen/a2l.py) is checked against the binary's symbols and DWARF.
Neither flag changes the arithmetic. The build record (sewt-target.json) holds the exact
command lines and `cc --version`: anything else is stale and rebuilt.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import TYPE_CHECKING

from sewt import atomic
from sewt.codegen import object_cache, toolchain
from sewt.codegen.toolchain import CASADI_EXTRA, PINNED_CFLAGS
from sewt.errors import UserError
from sewt.paths import TARGET_C

if TYPE_CHECKING:
    from sewt.codegen.a2l import SymbolMap

EXECUTABLE = "sewt-target"
INFO = "sewt-target.json"
A2L = "sewt-target.a2l"
# absolute addresses for XCP/A2L, and the layout in DWARF for the A2L generator's checks
ADDRESS_FLAGS = toolchain.NOPIE_CFLAGS
LINK_FLAGS = [*toolchain.NOPIE_LDFLAGS, "-pthread"]
# POSIX.1-2008 for clock_nanosleep and friends; _DEFAULT_SOURCE for the socket and
# SocketCAN headers (struct ifreq, if_nametoindex) that glibc hides under strict C99.
POSIX_DEFINES = [*toolchain.POSIX_FLAGS, "-D_DEFAULT_SOURCE"]
GENERATED_STEMS = [
    "sewt_model",
    "sewt_model_casadi",
    "sewt_pwm_map",
    "sewt_pwm_map_casadi",
    "sewt_can_daq",
    "sewt_pwm_channels",
    "sewt_target_params",
]
# rendered at build time from the manifest, beside the objects (gen/ stays as generated)
BOUNDS_SOURCES = ["sewt_xcp_bounds.c", "sewt_host_cmd_bounds.c"]


def target_sources(gen_dir: Path, xcp_dir: Path | None = None) -> list[Path]:
    missing = [s for s in GENERATED_STEMS if not (gen_dir / f"{s}.c").is_file()]
    if missing:
        raise UserError(f"{gen_dir}: generated {', '.join(missing)}.c missing "
                        "(run 'sewt generate' first)")
    xcp = sorted((TARGET_C / "xcp").glob("*.c"))
    bounds = [xcp_dir / name for name in BOUNDS_SOURCES] if xcp_dir is not None else []
    return [*sorted(TARGET_C.glob("*.c")), *xcp, *[gen_dir / f"{s}.c" for s in GENERATED_STEMS],
            *bounds]


def _render_bounds(gen_dir: Path, out_dir: Path) -> Path:
    from sewt.codegen.xcp_bounds import render_host_cmd_bounds, render_xcp_bounds

    manifest = json.loads((gen_dir / "manifest.json").read_text())
    xcp_dir = out_dir / "target_xcp"
    render_xcp_bounds(manifest, xcp_dir)
    render_host_cmd_bounds(manifest, xcp_dir)
    return xcp_dir


def target_plan(gen_dir: Path, out_dir: Path, cc: str, xcp_dir: Path) -> toolchain.Plan:
    incs = [f"-I{gen_dir}", f"-I{TARGET_C}", f"-I{TARGET_C / 'xcp'}", f"-I{xcp_dir}"]
    return toolchain.plan(
        cc, target_sources(gen_dir, xcp_dir), out_dir / "target_obj", out_dir / EXECUTABLE,
        lambda s: [*PINNED_CFLAGS, *POSIX_DEFINES, *ADDRESS_FLAGS, *incs,
                   *(CASADI_EXTRA if s.stem.endswith("_casadi") else [])],
        link_flags=LINK_FLAGS,
    )


def _record(out_dir: Path) -> dict[str, object]:
    try:
        return dict(json.loads((out_dir / INFO).read_text()))
    except (OSError, ValueError):
        return {}


def build_target(gen_dir: Path, out_dir: Path, cc: str, a2l: bool = True) -> Path:
    """Compile and link `out_dir/sewt-target` and (`a2l`) write `out_dir/sewt-target.a2l`;
    skipped when the build record says exactly this build was done."""
    target_sources(gen_dir)  # the generated files are there (a clear error otherwise)
    xcp_dir = _render_bounds(gen_dir, out_dir)
    p = target_plan(gen_dir, out_dir, cc, xcp_dir)
    if toolchain.is_current(_record(out_dir), p):
        if a2l and not (out_dir / A2L).is_file():
            write_a2l(gen_dir, p.output, out_dir / A2L)
        return p.output
    record = toolchain.build_record(p)
    exe, reused = toolchain.execute_counted(p)
    atomic.write_json(out_dir / INFO, {
        "executable": EXECUTABLE,
        **record,
        "cflags": [*PINNED_CFLAGS, *POSIX_DEFINES, *ADDRESS_FLAGS],
        "ldflags": LINK_FLAGS,
        "casadi_cflags": CASADI_EXTRA,
        "objects_reused": reused,  # by content hash (codegen/object_cache.py)
    })
    if a2l:
        write_a2l(gen_dir, exe, out_dir / A2L)
    return exe


# ---- the A2L of the built executable -------------------------------------------------------

# Where sewt-target keeps what the host measures and writes (target_c/target.h): the one
# static `target` (main.c) and the slave's counters (host_link.c).
def symbol_map(gen_dir: Path) -> SymbolMap:
    """The SymbolMap of sewt-target for codegen/a2l.py; the commands' limits are the ones
    the target enforces (codegen/host_commands.py)."""
    from sewt.codegen.a2l import Command, Extra, SymbolMap
    from sewt.codegen.host_commands import host_commands_of

    manifest = json.loads((gen_dir / "manifest.json").read_text())
    commands = [Command(c.a2l_name, f"target.host_cmd_shadow.{c.member}", c.lo, c.hi, c.unit,
                        c.doc) for c in host_commands_of(manifest)]
    extras = [
        Extra("tm", "target.tm", "", "target telemetry: step counter, supervisor, TET, DAQ"),
        Extra("host_cmd", "target.host_cmd", "", "operator commands as committed"),
        Extra("xcp", "sewt_xcp.stats", "", "XCP slave counters"),
        # exact to 1 us below 1.024 ms, refreshed every 1024 steps (target_c/rt_stats.h)
        Extra("wake_latency_pct", "target.wake_latency.pct", "ns",
              "wake-up latency p50/p99/p99.9/max and sample count since start"),
        Extra("tet_pct", "target.tet.pct", "ns",
              "task execution time p50/p99/p99.9/max and sample count since start"),
    ]
    return SymbolMap(inputs="target.in", outputs="target.out", states="target.model.x",
                     params="target.params_shadow", params_active="target.model.p",
                     extras=extras, commands=commands, epk="sewt_target_epk")


def write_a2l(gen_dir: Path, exe: Path, out: Path, host: str = "127.0.0.1",
              port: int = 5555) -> Path:
    """The A2L of `exe`, its addresses verified against the ELF symbols and DWARF."""
    from sewt.codegen.a2l import XcpEndpoint, generate_a2l

    cache = object_cache.directory()
    key = _a2l_key(gen_dir, exe, host, port) if cache is not None else ""
    if cache is not None and object_cache.fetch(cache, key, out, ".a2l"):
        return out  # the same executable and definitions: the same A2L, not parsed again
    manifest = json.loads((gen_dir / "manifest.json").read_text())
    generate_a2l(manifest, exe, symbol_map(gen_dir), out, XcpEndpoint(host=host, port=port))
    if cache is not None:
        object_cache.store(cache, key, out, ".a2l")
    return out


def _a2l_key(gen_dir: Path, exe: Path, host: str, port: int) -> str:
    """Everything the A2L is made from: the executable (symbols, DWARF), the manifest, the
    generator's own sources (codegen/a2l.py, this file) and the endpoint."""
    from sewt.codegen.generate import generator_sha256

    h = hashlib.sha256(f"{generator_sha256()}\0{host}\0{port}\0".encode())
    h.update(exe.read_bytes())
    h.update((gen_dir / "manifest.json").read_bytes())
    return h.hexdigest()
