"""sewt build [--config FILE] [--build-dir DIR]"""

from __future__ import annotations

import argparse

from sewt.host.commands._common import (
    add_allow_unstable,
    add_build_dir,
    add_config,
    check_design,
    config_of,
    layout_of,
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "build", help="compile the generated C (generating first if needed)",
        description="Compile with pinned flags (C99 -O2 -ffp-contract=off, no fast-math, "
        "-Wall -Wextra -Werror) into DIR/lib/libsewt.so, DIR/sewt-target and DIR/sewt-vwt. The "
        "compiler is $CC (default cc).",
    )
    add_config(p)
    add_build_dir(p, output=True)
    add_allow_unstable(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from sewt.codegen.pipeline import ensure_built

    layout = layout_of(args)
    cfg = config_of(args)
    check_design(args, cfg)
    pipe = ensure_built(cfg, layout)
    info = pipe.built.info
    state = "built" if pipe.rebuilt else "up to date"
    print(f"{state}: {pipe.built.library} ({info['cc_version']}; {' '.join(info['cflags'])})")
    from sewt.codegen.build_target import build_target
    from sewt.codegen.interfaces import build_interfaces, bus_load

    idefs = build_interfaces(pipe.defs.config)
    for warning in idefs.warnings:
        print(f"warning: {warning}")
    target = build_target(layout.gen, layout.root, info["cc"])
    print(f"built: {target} (CAN bus load {100 * bus_load(idefs.can):.0f} % at "
          f"{idefs.can.bitrate} bit/s)")
    from sewt.codegen.build_vwt import build_vwt

    print(f"built: {build_vwt(layout.gen, layout.root, info['cc'])} (virtual wind tunnel, "
          "generated wing at 3000 Hz)")
    return 0
