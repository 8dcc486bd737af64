"""`sewt build`: compile the generated C with pinned flags into the host shared library.

The flags are the bit-exactness contract: C99, -O2, no contraction into fused multiply-add
(-ffp-contract=off; GCC contracts by default on aarch64), no fast-math. They are written
into build.json next to the library, and a build whose flags or inputs differ is stale.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sewt.errors import UserError

PINNED_CFLAGS = [
    "-std=c99",
    "-O2",
    "-ffp-contract=off",
    "-fno-fast-math",
    "-Wall",
    "-Wextra",
    "-Werror",
]
# CasADi's generated math keeps a fixed signature (iw, mem) whether it uses them or not.
CASADI_EXTRA = ["-Wno-unused-parameter"]
LIBRARY = "libsewt.so"
BUILD_INFO = "build.json"


@dataclass(frozen=True)
class Built:
    library: Path
    info: dict[str, Any]


def default_cc() -> str:
    return os.environ.get("CC", "cc")


def compiler_version(cc: str) -> str:
    if shutil.which(cc) is None:
        raise UserError(f"compiler '{cc}' not found (set CC or install it)")
    out = subprocess.run([cc, "--version"], capture_output=True, text=True, check=False)
    return out.stdout.splitlines()[0] if out.stdout else cc


def _flags_for(source: Path) -> list[str]:
    return PINNED_CFLAGS + (CASADI_EXTRA if source.stem.endswith("_casadi") else [])


def library_sources(gen_dir: Path) -> list[Path]:
    return sorted(gen_dir.glob("*.c"))


def _inputs_sha(sources: list[Path], flags: list[str], cc: str) -> str:
    h = hashlib.sha256(" ".join([cc, *flags]).encode())
    for src in sources:
        h.update(src.name.encode())
        h.update(src.read_bytes())
    for hdr in sorted({p for s in sources for p in s.parent.glob("*.h")}):
        h.update(hdr.name.encode())
        h.update(hdr.read_bytes())
    return h.hexdigest()


def _compile(cc: str, source: Path, obj: Path, extra: list[str]) -> None:
    cmd = [cc, *_flags_for(source), *extra, "-fPIC", "-c", str(source), "-o", str(obj)]
    res = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if res.returncode != 0:
        raise UserError(f"{source}: compilation failed: {res.stderr.strip().splitlines()[0]}")


def build_library(
    gen_dir: Path,
    out_dir: Path,
    cc: str | None = None,
    extra_cflags: list[str] | None = None,
) -> Built:
    """Compile every generated .c file and link the shared library.

    `extra_cflags` exists for the tests that prove a non-pinned build is caught
    (e.g. -ffp-contract=fast -mfma); it is recorded in build.json like everything else.
    """
    cc = cc or default_cc()
    extra = list(extra_cflags or [])
    manifest_path = gen_dir / "manifest.json"
    if not manifest_path.is_file():
        raise UserError(f"{gen_dir}: no generated code (run 'sewt generate' first)")
    sources = library_sources(gen_dir)
    version = compiler_version(cc)
    obj_dir = out_dir / "obj"
    obj_dir.mkdir(parents=True, exist_ok=True)
    objects = [obj_dir / (s.stem + ".o") for s in sources]
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        pairs = zip(sources, objects, strict=True)
        jobs = [pool.submit(_compile, cc, s, o, extra) for s, o in pairs]
        for job in jobs:
            job.result()
    library = out_dir / LIBRARY
    # Link beside it, then rename: a process that has the old library loaded keeps its
    # mapping intact instead of seeing the file rewritten underneath it.
    partial = out_dir / f".{LIBRARY}.{os.getpid()}"
    link = [cc, "-shared", "-o", str(partial), *map(str, objects), "-lm"]
    res = subprocess.run(link, capture_output=True, text=True, check=False)
    if res.returncode != 0:
        partial.unlink(missing_ok=True)
        raise UserError(f"linking {library} failed: {res.stderr.strip()}")
    os.replace(partial, library)
    manifest = json.loads(manifest_path.read_text())
    info = {
        "library": LIBRARY,
        "cc": cc,
        "cc_version": version,
        "cflags": PINNED_CFLAGS,
        "casadi_cflags": CASADI_EXTRA,
        "extra_cflags": extra,
        "definition_sha256": manifest["definition_sha256"],
        "inputs_sha256": _inputs_sha(sources, PINNED_CFLAGS + extra, cc),
    }
    (out_dir / BUILD_INFO).write_text(json.dumps(info, indent=2) + "\n")
    return Built(library, info)


RUNNER = "sewt-verify-runner"


def runner_sources(gen_dir: Path, manifest: dict[str, Any]) -> list[Path]:
    """Just the blocks and the runner: nothing OS-specific, so any C99 cross compiler works."""
    names = [f"{b['c_name']}{suffix}" for b in manifest["blocks"].values()
             for suffix in (".c", "_casadi.c")]
    return [gen_dir / n for n in [*names, "sewt_verify.c", "runner/sewt_verify_runner.c"]]


def build_runner(
    gen_dir: Path, out_dir: Path, cc: str, extra_cflags: list[str] | None = None
) -> Path:
    """A static verification executable, for targets that run under an emulator (qemu-user)."""
    manifest = json.loads((gen_dir / "manifest.json").read_text())
    out_dir.mkdir(parents=True, exist_ok=True)
    compiler_version(cc)
    exe = out_dir / RUNNER
    objects = []
    for src in runner_sources(gen_dir, manifest):
        obj = out_dir / (src.stem + ".o")
        cmd = [cc, *_flags_for(src), *(extra_cflags or []), f"-I{gen_dir}", "-c", str(src),
               "-o", str(obj)]
        res = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if res.returncode != 0:
            raise UserError(f"{src}: compilation with {cc} failed: {res.stderr.strip()}")
        objects.append(str(obj))
    res = subprocess.run([cc, "-static", "-o", str(exe), *objects, "-lm"],
                         capture_output=True, text=True, check=False)
    if res.returncode != 0:
        raise UserError(f"linking {exe} with {cc} failed: {res.stderr.strip()}")
    return exe


def read_build(out_dir: Path) -> Built | None:
    path = out_dir / BUILD_INFO
    if not path.is_file():
        return None
    try:
        info = json.loads(path.read_text())
    except json.JSONDecodeError:
        return None
    lib = out_dir / str(info.get("library", LIBRARY))
    return Built(lib, info) if lib.is_file() else None


def is_current(built: Built, gen_dir: Path, cc: str) -> bool:
    """True when the library was built from exactly these sources, flags and compiler."""
    flags = PINNED_CFLAGS + list(built.info.get("extra_cflags", []))
    return built.info.get("inputs_sha256") == _inputs_sha(library_sources(gen_dir), flags, cc)
