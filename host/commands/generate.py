"""sewt generate [--config FILE] [--out DIR]"""

from __future__ import annotations

import argparse

from sewt import outputs
from sewt.host.commands._common import add_allow_unstable, add_config, check_design, config_of


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("generate", help="generate C for every block and the chained model",
                       description="Generate CasADi C, glue from templates, and manifest.json.")
    add_config(p)
    p.add_argument("--out", metavar="DIR", type=outputs.directory, default="build/gen",
                   help="output directory: new, empty, or a previous generation, which is replaced "
                   "(default build/gen)")
    add_allow_unstable(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from sewt.codegen.chain import build_definitions
    from sewt.codegen.generate import generate

    cfg = config_of(args)
    check_design(args, cfg)
    defs = build_definitions(cfg)
    gen = generate(defs, args.out)
    files = gen.manifest["files"]
    print(f"generated {len(files)} files in {args.out} "
          f"(definition {gen.definition_sha256[:12]}, design {defs.design.name})")
    if defs.design.placeholder:
        print("note: inner loop uses the PLACEHOLDER design (not synthesised)")
    return 0
