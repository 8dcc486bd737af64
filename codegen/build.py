"""`sewt build`: compile the generated C with pinned flags into the host shared library.

The flags and the compiler invocation are codegen/toolchain.py's. The build record
(build.json next to the library) holds the exact command lines and `cc --version`; a
library whose record differs from what would be run now is stale and rebuilt.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sewt import atomic
from sewt.codegen import toolchain
from sewt.codegen.toolchain import (  # noqa: F401  (imported from here by tests and bench)
    CASADI_EXTRA,
    PINNED_CFLAGS,
    compiler_version,
    default_cc,
)
from sewt.errors import UserError

LIBRARY = "libsewt.so"
BUILD_INFO = "build.json"
RUNNER = "sewt-verify-runner"


@dataclass(frozen=True)
class Built:
    library: Path
    info: dict[str, Any]


def library_sources(gen_dir: Path) -> list[Path]:
    return sorted(gen_dir.glob("*.c"))


def library_plan(gen_dir: Path, out_dir: Path, cc: str,
                 extra_cflags: list[str] | None = None) -> toolchain.Plan:
    extra = list(extra_cflags or [])
    return toolchain.plan(cc, library_sources(gen_dir), out_dir / "obj", out_dir / LIBRARY,
                          lambda s: [*toolchain.cflags_for(s), *extra, "-fPIC"],
                          link_flags=["-shared"])


def build_library(
    gen_dir: Path,
    out_dir: Path,
    cc: str | None = None,
    extra_cflags: list[str] | None = None,
) -> Built:
    """Compile every generated .c file and link the shared library.

    `extra_cflags` exists for the tests that prove a non-pinned build is caught
    (e.g. -ffp-contract=fast -mfma); it is recorded in build.json, and such a library is
    never current for `is_current`.
    """
    cc = cc or default_cc()
    manifest_path = gen_dir / "manifest.json"
    if not manifest_path.is_file():
        raise UserError(f"{gen_dir}: no generated code (run 'sewt generate' first)")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"{out_dir}: cannot write the build there ({exc.strerror})") from None
    p = library_plan(gen_dir, out_dir, cc, extra_cflags)
    record = toolchain.build_record(p)  # asks cc --version first: a clear error if missing
    _, reused = toolchain.execute_counted(p)
    manifest = json.loads(manifest_path.read_text())
    info = {
        "library": LIBRARY,
        **record,
        "cflags": PINNED_CFLAGS,
        "casadi_cflags": CASADI_EXTRA,
        "extra_cflags": list(extra_cflags or []),
        "definition_sha256": manifest["definition_sha256"],
        "objects_reused": reused,  # by content hash (codegen/object_cache.py)
    }
    atomic.write_json(out_dir / BUILD_INFO, info)
    return Built(p.output, info)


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
    toolchain.compiler_identity(cc)  # a missing cross compiler: one clear line
    extra = list(extra_cflags or [])
    p = toolchain.plan(cc, runner_sources(gen_dir, manifest), out_dir, out_dir / RUNNER,
                       lambda s: [*toolchain.cflags_for(s), *extra, f"-I{gen_dir}"],
                       link_flags=["-static"])
    return toolchain.execute(p)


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
    """True when the library was built exactly as `build_library(gen_dir, ..., cc)` would
    build it now: same command lines (pinned flags only), same compiler, same sources."""
    return toolchain.is_current(built.info, library_plan(gen_dir, built.library.parent, cc))
