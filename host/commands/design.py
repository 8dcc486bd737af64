"""sewt design [--config FILE] [--out FILE] [--wing FILE] [--name NAME] [--verify] [--json]"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from sewt import outputs, strict_json
from sewt.codegen.config import Config
from sewt.codegen.design_file import Design, load_design
from sewt.codegen.synthesis import loop_tuning as lt
from sewt.codegen.synthesis import structured
from sewt.codegen.synthesis.run import (
    DK_BOTH,
    DK_STARTS,
    METHOD_HINF,
    METHOD_MU,
    METHODS,
    WEIGHT_SETS,
    WEIGHTS_FIG10,
    synthesize,
    weights_of,
)
from sewt.errors import UserError
from sewt.host.commands._common import Progress, add_build_dir, add_config, config_of
from sewt.host.sil import verify
from sewt.host.wing.model import WingModel, load_wing

_SHOWN = [
    "synthesis_method", "mu_rp_upper", "gamma", "gamma_recomputed_reduced",
    "mu_rs_upper_bound_full_order",
    "mu_rs_upper_bound_discrete", "robustly_stable", "mu_rp_upper_bound", "order_full",
    "order_reduced",
    "discrete_loop_stable", "discrete_loop_stable_gla_off", "track_inner_over_outer",
    "gla_inner_over_outer", "synthesis_time_s", "mu_rp_lower",
]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "design", help="synthesise the robust inner-loop controller for the wing",
        description="Build the generalised plant of Fig. 10 (Table 1 weights, Eq. 9 "
        "uncertainty) for the wing, synthesise H∞ with SLICOT SB10FD (own γ search; "
        "closed loop and norm re-checked), bound μ for robust stability, reduce by "
        "balanced truncation, discretise (Tustin, Ts of the config), re-check the discrete "
        "loop with the delay, and write the design file. Exit 0 when robustly stable "
        "(with --verify: and every SIL scenario accepted).",
    )
    add_config(p)
    p.add_argument("--wing", metavar="FILE", help="wing model (.toml, .mat, .npz)")
    p.add_argument("--out", metavar="FILE", type=outputs.file, default="robust_inner_loop.json",
                   help="design file to write (default ./robust_inner_loop.json)")
    p.add_argument("--name", default="robust", help="design name written into the file")
    p.add_argument("--method", choices=(*METHODS, structured.METHOD), default=METHOD_HINF,
                   help="hinf: H∞ at fixed γ (default); mu: μ-synthesis, D-K iteration with "
                   "dynamic D scales (slow: minutes); structured: the shipped default's "
                   "fixed-structure loop (codegen/synthesis/structured.py), with --tune-loop "
                   "re-tuned on the whole closed loop")
    p.add_argument("--iterations", type=int, default=3, metavar="N",
                   help="D-K iterations for --method mu (default 3)")
    p.add_argument("--weights", choices=WEIGHT_SETS, default=None,
                   help="generalised plant for --method hinf|mu: fig10 (default; Table 1 "
                   "weights with the allocation matrix, the H∞ design's plant) or free "
                   "(free_allocation.py: four flap commands, allocation from the weights)")
    p.add_argument("--dk-start", choices=DK_STARTS, default=None,
                   help="--method mu: start the D-K iteration from the H∞ controller (hinf: "
                   "never worse than --method hinf), from D = I (identity), or from both "
                   "and keep the lower μ_RP (both, the default; twice the time)")
    p.add_argument("--tune-loop", action="store_true",
                   help="then tune the outer-loop poles, the moment and GLA input shaping and "
                   "a flap roll-off against the whole closed loop of `sewt analyze` "
                   "(Nelder-Mead, codegen/synthesis/loop_tuning.py; minutes)")
    p.add_argument("--from", dest="base", metavar="DESIGN",
                   help="with --tune-loop: tune this design (name or file) instead of "
                   "synthesising one (the shipped default: --from robust)")
    p.add_argument("--tune-evaluations", type=int, default=lt.MAX_EVALUATIONS, metavar="N",
                   help=f"closed-loop evaluations of the tuning (default {lt.MAX_EVALUATIONS})")
    p.add_argument("--verify", action="store_true",
                   help="then fly SIL scenarios 1-4 with the new design on the wing (what "
                   "`sewt sil N --wing W` says with a config naming the design) and report "
                   "each one's acceptance; exit 1 when one is not accepted")
    add_build_dir(p)
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.iterations < 1:
        raise UserError(f"--iterations {args.iterations}: must be at least 1")
    if args.base and not args.tune_loop:
        raise UserError(f"--from {args.base}: only with --tune-loop")
    if args.weights and args.method not in METHODS:
        raise UserError(f"--weights {args.weights}: only with --method hinf or mu")
    if args.dk_start and args.method != METHOD_MU:
        raise UserError(f"--dk-start {args.dk_start}: only with --method mu")
    if args.tune_evaluations < 1:
        raise UserError(f"--tune-evaluations {args.tune_evaluations}: must be at least 1")
    cfg = config_of(args)
    wing = load_wing(args.wing)
    print(f"sewt design: wing {wing.source} ({wing.n_states} states, delay "
          f"{wing.delay_s * 1e3:g} ms), method {args.method}", file=sys.stderr)
    if args.method == structured.METHOD and not args.base:
        with Progress("sewt design: structured loop",
                      total=args.tune_evaluations if args.tune_loop else None,
                      unit="evaluations") as progress:
            s, design = _structured(args, cfg, wing, progress.update)
    elif args.base:
        base = load_design(args.base, cfg.timing.ts_s)
        if base.metadata.get("synthesis_method") == structured.METHOD:
            raise UserError(f"--from {args.base}: a structured design is tuned with "
                            "--method structured --tune-loop")
        s = dict(base.metadata)
        design = base
    else:
        starts = 2 if (args.dk_start or DK_BOTH) == DK_BOTH else 1
        steps = (args.iterations + 1) * starts if args.method == METHOD_MU else None
        with Progress(f"sewt design: synthesising ({args.method})", total=steps,
                      unit="D-K iterations") as progress:
            rep = synthesize(wing, weights_of(args.weights or WEIGHTS_FIG10),
                             ts_s=cfg.timing.ts_s, method=args.method, name=args.name,
                             dk_iterations=args.iterations, dk_start=args.dk_start or DK_BOTH,
                             on_dk_step=progress.update)
        s, design = rep.summary, rep.design
    if args.tune_loop and design.metadata.get("synthesis_method") != structured.METHOD:
        with tempfile.TemporaryDirectory() as tmp, Progress(
                "sewt design: tuning the loop", total=args.tune_evaluations,
                unit="evaluations") as progress:
            res = lt.tune(cfg, design, wing, str(Path(tmp) / "candidate_inner_loop.json"),
                          max_evaluations=args.tune_evaluations, on_evaluation=progress.update)
        label = args.base or f"sewt design --method {args.method}"
        design = lt.tuned_design(design, res, args.name, label, wing)
        s = design.metadata
    design.save(args.out)
    flown = _verify(args, cfg, wing) if args.verify else {}
    flown_ok = all(r["accepted"] for r in flown.values())
    if args.json:
        shown = {k: s.get(k) for k in _SHOWN}
        if "loop_tuning" in s:
            shown["loop_tuning"] = {k: v for k, v in s["loop_tuning"].items()
                                    if k != "corner_figures"}
        if flown:
            shown |= {"sil": flown, "sil_accepted": flown_ok}
        print(strict_json.dumps(shown | {"out": str(args.out)}))
    else:
        for k in _SHOWN:
            print(f"  {k:32s} {s.get(k)}")
        if "loop_tuning" in s:
            print(f"  {'loop_tuning':32s} {s['loop_tuning']}")
        for m in s["disk_margins_flap_inputs"]:
            print(f"  disk margin flap {m['flap']}: ±{m['gain_margin_db']:.1f} dB, "
                  f"±{m['phase_margin_deg']:.1f}°")
        verdict = "robustly stable" if s["robustly_stable"] else "NOT robustly stable"
        print(f"  {verdict} for the Eq. 9 uncertainty (μ upper bound "
              f"{s['mu_rs_upper_bound_discrete']:.3f} < 1)" if s["robustly_stable"] else
              f"  {verdict}: μ upper bound {s['mu_rs_upper_bound_discrete']:.3f} >= 1")
        print(f"wrote {args.out}")
        for line in verify.lines(flown):
            print(line)
    return 0 if s["robustly_stable"] and flown_ok else 1


def _verify(args: argparse.Namespace, cfg: Config, wing: WingModel) -> dict[str, Any]:
    with Progress("sewt design: SIL scenarios with the new design", total=len(verify.SCENARIOS),
                  unit="scenarios") as progress:
        return verify.fly(cfg, Path(args.out), wing, Path(args.build_dir), progress.update)


def _structured(args: argparse.Namespace, cfg: Config, wing: WingModel,
                on_evaluation: Callable[[int], None]) -> tuple[dict[str, Any], Design]:
    """The structured loop from the shipped parameters; with --tune-loop, Nelder–Mead from
    there on the whole closed loop first."""
    t0 = time.perf_counter()
    params = structured.StructuredParams()
    extra: dict[str, Any] = {}
    if args.tune_loop:
        with tempfile.TemporaryDirectory() as tmp:
            res = structured.tune(cfg, wing, str(Path(tmp) / "candidate_inner_loop.json"),
                                  params, max_evaluations=args.tune_evaluations,
                                  on_evaluation=on_evaluation)
        params = res.params
        extra = {"tuning": {"evaluations": res.evaluations, "cost": res.cost,
                            "time_s": round(res.time_s, 1)}}
    design = structured.design(wing, params, cfg.timing.ts_s, args.name, extra)
    design.metadata["synthesis_time_s"] = round(time.perf_counter() - t0, 1)
    return design.metadata, design
