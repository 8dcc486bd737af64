"""Compile `sewt-target`: the hand-written runtime (target_c/) around the generated model.

Same pinned flags as the shared library (codegen/build.py: C99 -O2 -ffp-contract=off, no
fast-math, -Wall -Wextra -Werror), so the executable computes bit for bit what the library
computes; the runtime adds only the POSIX feature macros it needs for clocks and sockets.
Only the generated files the target uses are compiled: the chained model, the PWM map and
the interface code (CAN decoders, PWM table, parameter names), plus the XCP slave
(target_c/xcp/) and its bounds table rendered from the manifest.

The executable is non-PIE (`-fno-pie` / `-no-pie`) and carries DWARF (`-g`): XCP addresses
are the absolute addresses of the symbols, and the A2L written next to it
(`sewt-target.a2l`, codegen/a2l.py) is checked against the binary's symbols and DWARF.
Neither flag changes the arithmetic.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import TYPE_CHECKING

from sewt.codegen.build import CASADI_EXTRA, PINNED_CFLAGS, compiler_version
from sewt.errors import UserError
from sewt.paths import TARGET_C

if TYPE_CHECKING:
    from sewt.codegen.a2l import SymbolMap

EXECUTABLE = "sewt-target"
INFO = "sewt-target.json"
A2L = "sewt-target.a2l"
# absolute addresses for XCP/A2L, and the layout in DWARF for the A2L generator's checks
ADDRESS_FLAGS = ["-g", "-fno-pie"]
LINK_FLAGS = ["-no-pie", "-pthread"]
# POSIX.1-2008 for clock_nanosleep and friends; _DEFAULT_SOURCE for the socket and
# SocketCAN headers (struct ifreq, if_nametoindex) that glibc hides under strict C99.
POSIX_DEFINES = ["-D_POSIX_C_SOURCE=200809L", "-D_DEFAULT_SOURCE"]
GENERATED_STEMS = [
    "sewt_model",
    "sewt_model_casadi",
    "sewt_pwm_map",
    "sewt_pwm_map_casadi",
    "sewt_can_daq",
    "sewt_pwm_channels",
    "sewt_target_params",
]


def target_sources(gen_dir: Path, xcp_dir: Path | None = None) -> list[Path]:
    missing = [s for s in GENERATED_STEMS if not (gen_dir / f"{s}.c").is_file()]
    if missing:
        raise UserError(f"{gen_dir}: generated {', '.join(missing)}.c missing "
                        "(run 'sewt generate' first)")
    xcp = sorted((TARGET_C / "xcp").glob("*.c"))
    bounds = [xcp_dir / "sewt_xcp_bounds.c"] if xcp_dir is not None else []
    return [*sorted(TARGET_C.glob("*.c")), *xcp, *[gen_dir / f"{s}.c" for s in GENERATED_STEMS],
            *bounds]


def _render_bounds(gen_dir: Path, out_dir: Path) -> Path:
    """The slave's bounds table from the manifest, beside the objects (gen/ stays as
    generated)."""
    from sewt.codegen.a2l import render_xcp_bounds

    manifest = json.loads((gen_dir / "manifest.json").read_text())
    xcp_dir = out_dir / "target_xcp"
    render_xcp_bounds(manifest, xcp_dir)
    return xcp_dir


def _flags(source: Path, gen_dir: Path, xcp_dir: Path) -> list[str]:
    flags = [*PINNED_CFLAGS, *POSIX_DEFINES, *ADDRESS_FLAGS, f"-I{gen_dir}", f"-I{TARGET_C}",
             f"-I{TARGET_C / 'xcp'}", f"-I{xcp_dir}"]
    return flags + (CASADI_EXTRA if source.stem.endswith("_casadi") else [])


def _inputs_sha(sources: list[Path], gen_dir: Path, cc: str) -> str:
    h = hashlib.sha256(" ".join([cc, *PINNED_CFLAGS, *POSIX_DEFINES, *CASADI_EXTRA,
                                 *ADDRESS_FLAGS, *LINK_FLAGS]).encode())
    headers = sorted([*TARGET_C.glob("*.h"), *(TARGET_C / "xcp").glob("*.h"),
                      *gen_dir.glob("*.h")])
    for path in [*sources, *headers]:
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _compile(cc: str, source: Path, obj: Path, gen_dir: Path, xcp_dir: Path) -> None:
    cmd = [cc, *_flags(source, gen_dir, xcp_dir), "-c", str(source), "-o", str(obj)]
    res = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if res.returncode != 0:
        first = (res.stderr.strip().splitlines() or ["?"])[0]
        raise UserError(f"{source}: compilation failed: {first}")


def build_target(gen_dir: Path, out_dir: Path, cc: str, a2l: bool = True) -> Path:
    """Compile and link `out_dir/sewt-target` and (`a2l`) write `out_dir/sewt-target.a2l`;
    skipped when sources, flags and cc are unchanged."""
    target_sources(gen_dir)  # the generated files are there (a clear error otherwise)
    xcp_dir = _render_bounds(gen_dir, out_dir)
    sources = target_sources(gen_dir, xcp_dir)
    exe = out_dir / EXECUTABLE
    info_path = out_dir / INFO
    sha = _inputs_sha(sources, gen_dir, cc)
    if exe.is_file() and info_path.is_file():
        try:
            if json.loads(info_path.read_text()).get("inputs_sha256") == sha:
                if a2l and not (out_dir / A2L).is_file():
                    write_a2l(gen_dir, exe, out_dir / A2L)
                return exe
        except json.JSONDecodeError:
            pass
    version = compiler_version(cc)
    obj_dir = out_dir / "target_obj"
    obj_dir.mkdir(parents=True, exist_ok=True)
    objects = [obj_dir / f"{s.parent.name}_{s.stem}.o" for s in sources]
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        pairs = zip(sources, objects, strict=True)
        list(pool.map(lambda so: _compile(cc, so[0], so[1], gen_dir, xcp_dir), pairs))
    link = [cc, *LINK_FLAGS, "-o", str(exe), *map(str, objects), "-lm"]
    res = subprocess.run(link, capture_output=True, text=True, check=False)
    if res.returncode != 0:
        raise UserError(f"linking {exe} failed: {res.stderr.strip()}")
    info = {
        "executable": EXECUTABLE,
        "cc": cc,
        "cc_version": version,
        "cflags": [*PINNED_CFLAGS, *POSIX_DEFINES, *ADDRESS_FLAGS],
        "ldflags": LINK_FLAGS,
        "casadi_cflags": CASADI_EXTRA,
        "inputs_sha256": sha,
    }
    info_path.write_text(json.dumps(info, indent=2) + "\n")
    if a2l:
        write_a2l(gen_dir, exe, out_dir / A2L)
    return exe


# ---- the A2L of the built executable -------------------------------------------------------

# Where sewt-target keeps what the host measures and writes (target_c/target.h): the one
# static `target` (main.c) and the slave's counters (host_link.c).
COMMANDS = [  # name, member of host_cmd_t, lo, hi, unit, doc — the bounds of host_link.c
    ("arm_count", 0.0, 1.0e9, "", "arm requests: the host increments it"),
    ("disarm_count", 0.0, 1.0e9, "", "disarm requests: the host increments it"),
    ("ack_count", 0.0, 1.0e9, "", "fault acknowledgements: the host increments it"),
    ("ctrl_enable", 0.0, 1.0, "", "controller switch, 0 or 1"),
    ("gla_enable", 0.0, 1.0, "", "gust load alleviation switch, 0 or 1"),
    ("reset_count", 0.0, 1.0e9, "", "model-state resets (DISARMED only): the host increments it"),
]


def symbol_map(gen_dir: Path) -> SymbolMap:
    """The SymbolMap of sewt-target for codegen/a2l.py."""
    from sewt.codegen.a2l import Command, Extra, SymbolMap

    stick_hi = _stick_bound(gen_dir)
    # "cmd_": the model has inputs of the same names (what the target passes on)
    commands = [Command(f"cmd_{n}", f"target.host_cmd_shadow.{n}", lo, hi, u, d)
                for n, lo, hi, u, d in COMMANDS]
    commands.append(Command("cmd_stick_roll_rate_rad_s",
                            "target.host_cmd_shadow.stick_roll_rate_rad_s", -stick_hi, stick_hi,
                            "rad/s", "pilot stick: roll-rate command"))
    extras = [
        Extra("tm", "target.tm", "", "target telemetry: step counter, supervisor, TET, DAQ"),
        Extra("host_cmd", "target.host_cmd", "", "operator commands as committed"),
        Extra("xcp", "sewt_xcp.stats", "", "XCP slave counters"),
    ]
    return SymbolMap(inputs="target.in", outputs="target.out", states="target.model.x",
                     params="target.params_shadow", params_active="target.model.p",
                     extras=extras, commands=commands)


def _stick_bound(gen_dir: Path) -> float:
    """Half the supervisor's stick bound (SEWT_TARGET_STICK_MAX_RAD_S): the pilot model's
    rate limit, as host_link.c computes it. Read from the generated header, the one source."""
    text = (gen_dir / "sewt_target_config.h").read_text()
    m = re.search(r"#define SEWT_TARGET_STICK_MAX_RAD_S \(([^)]+)\)", text)
    if m is None:
        raise UserError(f"{gen_dir}/sewt_target_config.h: no SEWT_TARGET_STICK_MAX_RAD_S")
    return 0.5 * float(m.group(1))


def write_a2l(gen_dir: Path, exe: Path, out: Path, host: str = "127.0.0.1",
              port: int = 5555) -> Path:
    """The A2L of `exe`, its addresses verified against the ELF symbols and DWARF."""
    from sewt.codegen.a2l import XcpEndpoint, generate_a2l

    manifest = json.loads((gen_dir / "manifest.json").read_text())
    generate_a2l(manifest, exe, symbol_map(gen_dir), out, XcpEndpoint(host=host, port=port))
    return out
