"""sewt demo: the default setup end to end — generate, build, verify, run the paper's three
scenarios and the engagement scenario in SIL against the stand-in wing, write their plots,
summarise."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from sewt import outputs
from sewt.codegen.config import Config
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import Layout, ensure_built
from sewt.codegen.verify import verify
from sewt.errors import UserError
from sewt.paths import DEFAULT_BUILD


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="generate, build, verify and run the four scenarios (SIL)",
                       description="Generate, build and verify the default setup, run the "
                       "paper's three scenarios and the engagement scenario 4 in SIL and write "
                       "their plots; print a summary. "
                       "Exit 0 when the proof holds and every scenario meets its acceptance.")
    p.add_argument("--steps", type=int, default=100_000, metavar="N",
                   help="random chained-model steps for verification (default 100000)")
    p.add_argument("--plots", type=outputs.directory, default=str(DEFAULT_BUILD / "demo"),
                   metavar="DIR",
                   help=f"where the scenario figures go (default {DEFAULT_BUILD / 'demo'})")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.steps < 0:
        raise UserError(f"--steps {args.steps}: expected 0 or more random steps")
    outputs.check_dir(DEFAULT_BUILD, "build folder")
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
    t2 = time.perf_counter()
    accepted = _scenarios(cfg, lib, args.plots)
    print(f"time:      generate+build {t_build:.1f} s, verify {t2 - t1:.1f} s, "
          f"scenarios {time.perf_counter() - t2:.1f} s")
    return 0 if report.mismatch is None and accepted else 1


def _scenarios(cfg: Config, lib: ModelLibrary, plots: Path) -> bool:
    """The SIL scenarios on the library just verified; one summary line each."""
    from sewt.host.sil import session
    from sewt.host.wing import load_wing

    wing = load_wing()
    ok = True
    for number in (1, 2, 3, 4):
        res = session.run(cfg, number, wing, (lib.instance("model"), lib.instance("pwm_map")))
        files = session.write_outputs(res, cfg, plots, None)
        shown = ", ".join(f"{k} {v:.3g}" for k, v in res.metrics.items()
                          if k in SUMMARY and isinstance(v, float))
        verdict = "PASS" if res.accepted else "FAIL"
        print(f"sil {number}:     {verdict}  {shown}  ({', '.join(f.name for f in files)})")
        ok &= res.accepted
    print(f"plots:     {plots}")
    return ok


SUMMARY = ["phi_max_deg", "phi_overshoot_deg", "phi_final_deg", "inner_outer_ratio",
           "phi_max_abs_deg", "rate_rms_error_deg_s", "flap_max_deg", "p_max_deg_s",
           "p_ref_max_deg_s", "gla_rms_reduction", "gla_flap_max_deg", "gla_flap_peak_deg",
           "inner_flap_gla_max_deg", "engage_flap_jump_deg", "engage_flap_peak_deg"]
