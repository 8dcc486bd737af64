"""sewt scenario run 1|2|3|4 [--json] [--out FILE.mf4] [--vwt HOST:PORT] [--build-dir DIR]

The paper's scenarios against the live target: the stick profile (1, 2) or the harmonic
gust through the virtual wind tunnel's control port (3: controller and GLA off, then on at
6 s), every signal recorded at 1 kHz meanwhile, the figures of merit as `sewt sil N --json`
computes them. 4: bumpless engagement, live: 20 s armed with the controller off, the stick
fully deflected, half the gust running and the sensors biased as in `sewt sil 4` (the
tunnel's `bias` command, like the gust through its control port), then controller and GLA
on together; `engage_flap_jump_deg` and `engage_flap_peak_deg` as `sewt sil 4`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from sewt import outputs, strict_json
from sewt.errors import UserError
from sewt.host import live_scenario as live
from sewt.host.commands._common import Progress, add_build_dir, add_gust_hz, gust_hz_of
from sewt.host.link import Session, connect


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "scenario", help="run a paper scenario against the live target",
        usage="sewt scenario run {1,2,3,4} [--json] [--out FILE.mf4] [--vwt HOST:PORT] "
        "[--gust-hz F] [--build-dir DIR] [--key FILE]",
        description="Arms the loaded target, plays scenario 1 (full stick, Fig. 11), 2 "
        "(alternating stick, Fig. 12) or 3 (8.5 Hz gust from the vwt, controller and GLA "
        "switched on at 6 s, Figs. 13-14) or 4 (engagement after 20 s with the controller off, "
        "stick deflected, gust on) while recording every signal, disarms, and prints "
        "the figures of merit. Exit 0 when the scenario's acceptance holds, 1 otherwise.",
    )
    p.add_argument("action", choices=["run"], metavar="run", help="run the scenario")
    p.add_argument("number", type=int, choices=[1, 2, 3, 4], metavar="{1,2,3,4}",
                   help="1 full stick (Fig. 11), 2 alternating stick (Fig. 12), 3 gust (Figs. "
                   "13-14, needs the vwt), 4 engagement after 20 s not engaged (needs the vwt)")
    add_build_dir(p)
    p.add_argument("--key", type=Path, metavar="FILE", help="seed & key secret (default: "
                   "the session's)")
    p.add_argument("--vwt", default="127.0.0.1:20011", metavar="HOST:PORT",
                   help="the virtual wind tunnel's control port (default 127.0.0.1:20011)")
    p.add_argument("--out", type=outputs.file, metavar="FILE.mf4",
                   help="recording (default DIR/scenarioN.mf4)")
    add_gust_hz(p)
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.set_defaults(func=run)


def _keep(flight: live.Flight, out: Path, meta: dict[str, str], stream: Any) -> None:
    """After an error: what was recorded goes to `out` (temporary file + rename, as always),
    and the line says where, before the error's own line. If even that fails, the line says
    where the samples are instead (write_mf4 keeps its temporary file and names it)."""
    from sewt.host.recording import gap_report, write_mf4

    rec = flight.rec
    if rec is None or not rec.samples:
        return
    rec.meta = dict(meta) if flight.complete else {**meta, "stopped_early": "1"}
    early = "" if flight.complete else " (stopped early)"
    try:
        write_mf4(rec, out)
    except UserError as exc:
        print(f"sewt scenario: {exc}", file=sys.stderr, flush=True)
        return
    print(f"wrote {out}: {gap_report(rec)}{early}", file=stream, flush=True)


def run(args: argparse.Namespace) -> int:
    from sewt.host.recording import gap_report, run_metadata, write_mf4
    from sewt.host.sil import scenarios
    from sewt.host.wing import load_wing

    gust_hz = gust_hz_of("sewt scenario", args.number, args)
    session = Session.load(args.build_dir)
    amplitude = load_wing(None).gust_amplitude_m_s
    sc = scenarios.get(args.number, amplitude, gust_hz)
    out = args.out or outputs.check_file(args.build_dir / f"scenario{args.number}.mf4", "recording")
    meta = run_metadata(args.build_dir, scenario=str(args.number), title=sc.title,
                        t_switch_s=f"{sc.t_switch_s:g}", gust_hz=f"{sc.gust_frequency_hz:g}")
    flight = live.Flight()
    try:
        with connect(session, unlock=True, key_file=args.key) as xcp, \
                Progress(f"sewt scenario run {args.number}", sc.duration_s) as bar:
            live.fly(xcp, sc, args.vwt, amplitude, bar.update, flight)
    except BaseException:
        # the samples taken are not lost: on disk before the error reaches the user
        _keep(flight, out, meta, sys.stderr if args.json else sys.stdout)
        raise
    rec = flight.rec
    rec.meta = meta
    write_mf4(rec, out)
    v = live.verdict(rec, sc)
    doc = {"scenario": args.number, "title": sc.title, "accepted": v["accepted"], "live": True,
           **v["metrics"], "samples": rec.samples, "samples_lost": v["samples_lost"],
           "gaps": v["gaps"], "states": v["states"], "faults": v["faults"],
           "recording": str(out)}
    if args.json:
        print(strict_json.dumps(doc))
    else:
        for k, val in doc.items():
            print(f"{k:>24}: {val}")
    print(f"wrote {out}: {gap_report(rec)}", file=sys.stderr if args.json else sys.stdout)
    if "FAULT" in v["states"]:
        print(f"warning: the target faulted during the run ({v['faults']})", file=sys.stderr)
    return 0 if v["accepted"] else 1
