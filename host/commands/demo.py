"""sewt demo: the default setup end to end — generate, build, verify, summarise."""

from __future__ import annotations

import argparse
import sys
import time

from sewt.codegen.config import Config
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import Layout, ensure_built
from sewt.codegen.verify import verify
from sewt.paths import DEFAULT_BUILD


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="generate, build and verify the built-in default setup",
                       description="Generate, build and verify the default setup; print a summary.")
    p.add_argument("--steps", type=int, default=100_000, metavar="N",
                   help="random chained-model steps for verification (default 100000)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    cfg, layout = Config(), Layout(DEFAULT_BUILD)
    pipe = ensure_built(cfg, layout)
    t_build = time.perf_counter() - t0
    m = pipe.generated.manifest
    print(f"generated: {len(m['files'])} files in {layout.gen} "
          f"(definition {m['definition_sha256'][:12]})")
    print(f"built:     {pipe.built.library} with {pipe.built.info['cc_version']}")
    design = m["design"]
    kind = "PLACEHOLDER, not synthesised" if design["placeholder"] else "synthesised"
    print(f"design:    {design['name']} (order {design['order']}, {kind})")
    print(f"model:     {len(m['blocks'])} blocks, step of "
          f"{m['blocks']['model']['n_ops']} operations at Ts = {m['ts_s']} s")
    lib = ModelLibrary(pipe.built.library, layout.gen / "sewt_ffi.h", pipe.defs)
    t1 = time.perf_counter()
    report = verify(lib, args.steps, 1, progress=lambda s: print(f"  verify {s}", file=sys.stderr))
    print(report.line())
    print(f"time:      generate+build {t_build:.1f} s, verify {time.perf_counter() - t1:.1f} s")
    return 0 if report.mismatch is None else 1
