"""Compile `sewt-target`: the hand-written runtime (target_c/) around the generated model.

Same pinned flags as the shared library (codegen/build.py: C99 -O2 -ffp-contract=off, no
fast-math, -Wall -Wextra -Werror), so the executable computes bit for bit what the library
computes; the runtime adds only the POSIX feature macros it needs for clocks and sockets.
Only the generated files the target uses are compiled: the chained model, the PWM map and
the interface code (CAN decoders, PWM table, parameter names).
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from sewt.codegen.build import CASADI_EXTRA, PINNED_CFLAGS, compiler_version
from sewt.errors import UserError
from sewt.paths import TARGET_C

EXECUTABLE = "sewt-target"
INFO = "sewt-target.json"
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


def target_sources(gen_dir: Path) -> list[Path]:
    missing = [s for s in GENERATED_STEMS if not (gen_dir / f"{s}.c").is_file()]
    if missing:
        raise UserError(f"{gen_dir}: generated {', '.join(missing)}.c missing "
                        "(run 'sewt generate' first)")
    return sorted(TARGET_C.glob("*.c")) + [gen_dir / f"{s}.c" for s in GENERATED_STEMS]


def _flags(source: Path, gen_dir: Path) -> list[str]:
    flags = [*PINNED_CFLAGS, *POSIX_DEFINES, f"-I{gen_dir}", f"-I{TARGET_C}"]
    return flags + (CASADI_EXTRA if source.stem.endswith("_casadi") else [])


def _inputs_sha(sources: list[Path], gen_dir: Path, cc: str) -> str:
    h = hashlib.sha256(" ".join([cc, *PINNED_CFLAGS, *POSIX_DEFINES, *CASADI_EXTRA]).encode())
    headers = sorted([*TARGET_C.glob("*.h"), *gen_dir.glob("*.h")])
    for path in [*sources, *headers]:
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _compile(cc: str, source: Path, obj: Path, gen_dir: Path) -> None:
    cmd = [cc, *_flags(source, gen_dir), "-c", str(source), "-o", str(obj)]
    res = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if res.returncode != 0:
        first = (res.stderr.strip().splitlines() or ["?"])[0]
        raise UserError(f"{source}: compilation failed: {first}")


def build_target(gen_dir: Path, out_dir: Path, cc: str) -> Path:
    """Compile and link `out_dir/sewt-target`; skipped when sources, flags and cc are unchanged."""
    sources = target_sources(gen_dir)
    exe = out_dir / EXECUTABLE
    info_path = out_dir / INFO
    sha = _inputs_sha(sources, gen_dir, cc)
    if exe.is_file() and info_path.is_file():
        try:
            if json.loads(info_path.read_text()).get("inputs_sha256") == sha:
                return exe
        except json.JSONDecodeError:
            pass
    version = compiler_version(cc)
    obj_dir = out_dir / "target_obj"
    obj_dir.mkdir(parents=True, exist_ok=True)
    objects = [obj_dir / f"{s.parent.name}_{s.stem}.o" for s in sources]
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        pairs = zip(sources, objects, strict=True)
        list(pool.map(lambda so: _compile(cc, so[0], so[1], gen_dir), pairs))
    link = [cc, "-o", str(exe), *map(str, objects), "-lm"]
    res = subprocess.run(link, capture_output=True, text=True, check=False)
    if res.returncode != 0:
        raise UserError(f"linking {exe} failed: {res.stderr.strip()}")
    info = {
        "executable": EXECUTABLE,
        "cc": cc,
        "cc_version": version,
        "cflags": [*PINNED_CFLAGS, *POSIX_DEFINES],
        "casadi_cflags": CASADI_EXTRA,
        "inputs_sha256": sha,
    }
    info_path.write_text(json.dumps(info, indent=2) + "\n")
    return exe
