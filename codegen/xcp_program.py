"""Executables the A2L can describe: non-PIE, with DWARF, the pinned flags
(codegen/toolchain.py). Used for the XCP slave's test programs and harnesses."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

from sewt.codegen import toolchain
from sewt.codegen.toolchain import POSIX_FLAGS
from sewt.codegen.xcp_bounds import render_xcp_bounds
from sewt.paths import TARGET_C

NOPIE_FLAGS = [*toolchain.NOPIE_CFLAGS, *toolchain.NOPIE_LDFLAGS]


def compile_executable(
    sources: Sequence[Path],
    include_dirs: Sequence[Path],
    out: Path,
    cc: str | None = None,
    extra_flags: Sequence[str] = (),
) -> Path:
    """Compile and link `sources` with the pinned flags into a non-PIE executable.

    `extra_flags` go to every compile and the link (tests: sanitizers)."""
    incs = [f"-I{d}" for d in include_dirs]
    p = toolchain.plan(
        cc or toolchain.default_cc(), sources, out.parent / f"{out.name}.obj", out,
        lambda s: [*toolchain.cflags_for(s), *POSIX_FLAGS, *toolchain.NOPIE_CFLAGS,
                   *extra_flags, *incs],
        link_flags=[*NOPIE_FLAGS, *extra_flags],
    )
    return toolchain.execute(p)


def xcp_sources() -> list[Path]:
    """The slave's C files (target_c/xcp)."""
    return sorted((TARGET_C / "xcp").glob("*.c"))


def build_xcp_program(
    main: Path,
    gen_dir: Path,
    out_dir: Path,
    cc: str | None = None,
    extra_flags: Sequence[str] = (),
) -> Path:
    """`main` linked with the generated model, the bounds table and the XCP slave, non-PIE.

    The bounds table is rendered from gen_dir's manifest into out_dir first. Returns the
    executable out_dir/<main stem>."""
    manifest = json.loads((gen_dir / "manifest.json").read_text())
    bounds = [p for p in render_xcp_bounds(manifest, out_dir) if p.suffix == ".c"]
    sources = [
        main,
        gen_dir / "sewt_model.c",
        gen_dir / "sewt_model_casadi.c",
        *bounds,
        *xcp_sources(),
    ]
    incs = [gen_dir, TARGET_C / "xcp", out_dir]
    return compile_executable(sources, incs, out_dir / main.stem, cc, extra_flags)
