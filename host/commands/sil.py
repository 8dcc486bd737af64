"""sewt sil SCENARIO [--json] [--plots DIR] [--trace FILE] [--config FILE] [--wing FILE]
[--build-dir DIR] [--gust-amplitude M_S] [--gust-hz F]"""

from __future__ import annotations

import argparse
import sys

from sewt import outputs, strict_json
from sewt.errors import UserError
from sewt.host.commands._common import (
    add_build_dir,
    add_config,
    add_gust_hz,
    config_of,
    gust_hz_of,
)
from sewt.host.sil import session
from sewt.host.wing.model import load_wing


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sil", help="run a paper scenario in software-in-the-loop against the stand-in wing",
        description="The whole chain at 1 kHz: controller and roll simulation from the "
        "generated shared library, the wing integrated at 3 kHz, DAQ at 3000 Hz (mean per "
        "step, raw counts), PWM at 560 Hz. Scenarios: 1 full right stick and release "
        "(Fig. 11), 2 alternating stick (Fig. 12), 3 harmonic 8.5 Hz gust with the "
        "controller switched on part-way (Figs. 13-14), 4 engagement after 20 s not engaged "
        "with biased sensors, the gust and the stick deflected. Exit 0 when the scenario's "
        "acceptance holds, 1 otherwise.",
    )
    p.add_argument("scenario", type=int, choices=[1, 2, 3, 4], help="scenario number")
    add_config(p)
    add_build_dir(p, output=True)
    p.add_argument("--wing", metavar="FILE",
                   help="wing model: a .toml parameter file, or a .mat/.npz state space "
                   "(default: the shipped stand-in wing)")
    p.add_argument("--gust-amplitude", type=float, metavar="M_S",
                   help="scenario 3 gust amplitude in m/s (default: the wing file's "
                   "[gust] harmonic_amplitude_m_s, 0.5 m/s for a .mat/.npz model)")
    add_gust_hz(p)
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--plots", metavar="DIR", type=outputs.directory,
                   help="write PNG figures into DIR")
    p.add_argument("--trace", metavar="FILE", type=outputs.file, help="write every signal as CSV")
    p.add_argument("--record", metavar="FILE.mf4", type=outputs.file,
                   help="write the run as a recording `sewt replay` proves: the model's "
                   "inputs, outputs and states per step, parameters and hashes (MDF4)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    cfg = config_of(args)
    wing = load_wing(args.wing)
    if args.gust_amplitude is not None and not 0.0 < args.gust_amplitude <= 5.0:
        raise UserError(f"--gust-amplitude {args.gust_amplitude}: expected 0 < m/s <= 5")
    gust_hz = gust_hz_of("sewt sil", args.scenario, args)
    if args.record is not None:
        from sewt.host.recording import check_writable

        check_writable(args.record)  # now, not after the run
    res = session.run(cfg, args.scenario, wing, build_root=args.build_dir,
                      gust_amplitude_m_s=args.gust_amplitude, gust_frequency_hz=gust_hz,
                      record=args.record is not None)
    meta = {"config": str(args.config or "built-in"), "wing": str(args.wing or "built-in"),
            "gust_hz": repr(gust_hz)}
    written = session.write_outputs(res, cfg, args.plots, args.trace, args.record, meta)
    if args.json:
        doc = {"scenario": args.scenario, "title": res.scenario.title,
               "design": cfg.inner_loop.design_file, "accepted": res.accepted, **res.metrics}
        print(strict_json.dumps(doc))
        print(session.table(res), file=sys.stderr)
    else:
        print(session.table(res))
        for path in written:
            print(f"wrote {path}")
    return 0 if res.accepted else 1
