"""sewt analyze [--config FILE] [--wing FILE] [--json]"""

from __future__ import annotations

import argparse
import math
import sys

from sewt import strict_json
from sewt.codegen.chain import build_definitions
from sewt.codegen.synthesis.loop_analysis import analyze
from sewt.host.commands._common import add_config, config_of
from sewt.host.wing.model import load_wing


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "analyze", help="linear analysis of the whole closed loop (margins, envelope, GLA sweep)",
        description="Linearise the chained model (outer loop, control interface, inner loop, "
        "roll simulation) from its CasADi definition, close it with the wing as the SIL flies "
        "it (3 kHz ZOH lifted to the 1 kHz step, DAQ mean, transport delay, PWM latch) and "
        "report disk margins at the flap inputs (all flaps together and loop at a time), the "
        "common gain margin, the spectral radius, stability over an envelope of wings and "
        "the gust-frequency sweep of the GLA. Exit 0 when every check of issue 11 holds "
        "(stable everywhere, simultaneous disk margin >= 6 dB, GLA amplification <= 1.2, "
        "reduction >= 66 %% at 8.5 Hz, torsion not raised by > 20 %%), 1 otherwise.",
    )
    add_config(p)
    p.add_argument("--wing", metavar="FILE", help="wing model (.toml, .mat, .npz)")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    p.set_defaults(func=run)


def _db(x: float) -> str:
    return f"±{x:.1f} dB" if math.isfinite(x) else "inf"


def run(args: argparse.Namespace) -> int:
    cfg = config_of(args)
    wing = load_wing(args.wing)
    res = analyze(build_definitions(cfg), wing)
    if args.json:
        print(strict_json.dumps(res))
        return 0 if res["accepted"] else 1
    print(f"sewt analyze: design {res['design']}, wing {res['wing']}")
    print(f"  spectral radius              {res['spectral_radius']:.6f}"
          f" ({'stable' if res['stable'] else 'UNSTABLE'})")
    if res["stable"]:
        print(f"  disk margin, all flaps       {_db(res['disk_margin_simultaneous_db'])}, "
              f"±{res['disk_margin_simultaneous_deg']:.1f}° "
              f"(critical {res['disk_margin_simultaneous_critical_hz']:.2f} Hz)")
        for m in res["disk_margins_loop_at_a_time"]:
            print(f"  disk margin, flap {m['flap']} alone   {_db(m['gain_margin_db'])}, "
                  f"±{m['phase_margin_deg']:.1f}°")
        lo, hi = res["common_gain_range_db"]
        print(f"  common gain margin           {lo:+.1f} / {hi:+.1f} dB")
        print(f"  GLA amplification max        {res['gla_amplification_max']:.3f} at "
              f"{res['gla_amplification_max_at_hz']:.2f} Hz")
        red = ", ".join(f"{h} Hz {100 * r:+.0f} %" for h, r in res["gla_reduction_at_hz"].items())
        print(f"  GLA reduction                {red}")
        off = ", ".join(f"{r['wing']} {100 * r['gla_reduction_design_hz']:+.0f} %"
                        for r in res.get("gla_off_nominal", []))
        if off:
            print(f"  GLA at 8.5 Hz off nominal    {off} (amplification up to "
                  f"{res['gla_amplification_off_nominal_max']:.2f}; reported, not checked)")
        print(f"  torsion change at 8.5 Hz     {100 * res['torsion_change_design_hz']:+.0f} % "
              f"(max {100 * res['torsion_change_max']:+.0f} % at "
              f"{res['torsion_change_max_at_hz']:.1f} Hz)")
        print(f"  torsion peak over 1-20 Hz    {100 * res['torsion_peak_change']:+.0f} % "
              f"(closed-loop peak at {res['torsion_peak_closed_at_hz']:.1f} Hz; reported, "
              "not checked)")
    bound = res["torsion_gla_flap_bound_deg"]
    print(f"  torsion and reduction goals  need ≥ {bound:.2f}° of flap on this wing (limit "
          f"{res['gla_flap_limit_deg']:g}°): "
          f"{'feasible' if res['torsion_target_feasible'] else 'no controller meets both'}")
    print(f"  within that flap limit       at {100 * res['gla_reduction_goal']:.0f} % reduction "
          f"torsion rises ≥ {100 * res['torsion_change_least_at_gla_reduction']:+.0f} %; at "
          f"{100 * res['torsion_change_goal']:+.0f} % torsion reduction ≤ "
          f"{100 * res['gla_reduction_most_at_torsion_cap']:.0f} %")
    print(f"  envelope                     {res['envelope_points']} points, "
          f"{res['envelope_unstable_points']} unstable")
    for pt in res["envelope_unstable"][:10]:
        print(f"    unstable: {pt}")
    failed = [k for k, ok in res["checks"].items() if not ok]
    print("  accepted" if res["accepted"] else f"  NOT accepted: {', '.join(failed)}",
          file=sys.stderr)
    return 0 if res["accepted"] else 1
