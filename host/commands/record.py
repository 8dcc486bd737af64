"""sewt record --seconds S --out FILE.mf4 [--csv FILE]; sewt plot FILE [--out DIR]"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from sewt import outputs
from sewt.errors import UserError
from sewt.host.commands._common import Progress, add_build_dir

if TYPE_CHECKING:
    from sewt.host.recording import Recording


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "record", help="record every signal of the live target at 1 kHz into MDF4",
        description="XCP DAQ of every measurement in the A2L on the 1 kHz step event, "
        "written with asammdf (units, descriptions, integer counters, the DAQ timestamps, "
        "the parameter writes; definition hash, design, date in the header). Lost "
        "samples are found from the target's step counter and reported; exit 1 if any.",
    )
    add_build_dir(p)
    p.add_argument("--seconds", type=float, required=True, metavar="S",
                   help="how long to record, in seconds (Ctrl-C stops early and keeps the samples)")
    p.add_argument("--out", type=outputs.file, required=True, metavar="FILE.mf4",
                   help="the MDF4 recording to write (checked before recording starts)")
    p.add_argument("--csv", type=outputs.file, metavar="FILE", help="also write CSV")
    p.set_defaults(func=run_record)
    p = sub.add_parser("plot", help="PNG figures (like the paper's Figs. 11-14) of a recording")
    p.add_argument("file", type=Path, metavar="FILE.mf4", help="a recording of 'sewt record' "
                   "or 'sewt scenario run'")
    p.add_argument("--out", type=outputs.directory, metavar="DIR",
                   help="folder for the PNGs (default: beside FILE)")
    p.add_argument("--scenario", type=int, choices=[1, 2, 3],
                   help="figure kind (default: from the recording's metadata, else 1)")
    p.set_defaults(func=run_plot)


def run_record(args: argparse.Namespace) -> int:
    from sewt.host.link import Session, connect
    from sewt.host.recording import check_writable, measurements, record

    if not args.seconds > 0:
        raise UserError("--seconds must be > 0")
    for path in (args.out, args.csv):
        if path is not None:
            check_writable(path)  # now, not after the recording
    session = Session.load(args.build_dir)
    target = f"{session.host}:{session.xcp_port}"

    def save_partial(rec: Recording) -> None:
        if rec.samples:
            _save(args, rec, target, stopped_early=True)

    started: list[bool] = []

    def say_started(_t: float) -> None:
        if not started:  # the DAQ runs: from now on ^C keeps what was taken
            started.append(True)
            print(f"recording {args.seconds:g} s to {args.out} (Ctrl-C stops early and keeps "
                  "the samples)", flush=True)

    with connect(session) as xcp, Progress("sewt record", args.seconds) as bar:
        def tick(t: float) -> None:
            say_started(t)
            bar.update(t)

        rec = record(xcp, measurements(xcp), args.seconds, on_tick=tick,
                     on_interrupt=save_partial)
    _save(args, rec, target)
    return 0 if rec.gaps()[1] == 0 else 1


def _save(args: argparse.Namespace, rec: Recording, target: str, stopped_early: bool = False
          ) -> None:
    from sewt.host.recording import gap_report, run_metadata, write_csv, write_mf4

    rec.meta = run_metadata(args.build_dir, target=target)
    if stopped_early:
        rec.meta["stopped_early"] = "1"
    write_mf4(rec, args.out)
    early = " (stopped early)" if stopped_early else ""
    print(f"wrote {args.out}: {len(rec.names)} signals, {gap_report(rec)}{early}", flush=True)
    if args.csv:
        write_csv(rec, args.csv)
        print(f"wrote {args.csv}", flush=True)


def trace_of(rec: object) -> object:
    """A SIL Trace from a recording, so the SIL's figure functions draw it."""
    from sewt.host.recording import Recording
    from sewt.host.sil.runner import Trace

    assert isinstance(rec, Recording)
    d = rec.data
    n = rec.samples
    zero = np.zeros(n)
    outputs = {k: v for k, v in d.items() if "." not in k}
    applied = np.column_stack([d.get(f"tm.flap{i}_rad", zero) for i in range(1, 5)])
    return Trace(rec.t_s, d.get("stick_roll_rate_rad_s", zero), d.get("ctrl_enable", zero),
                 d.get("gla_enable", zero), zero, outputs, applied, zero, zero)


def run_plot(args: argparse.Namespace) -> int:
    from sewt.codegen.config import Config
    from sewt.host.recording import read_mf4
    from sewt.host.sil import plots, scenarios
    from sewt.host.sil.runner import Trace

    rec = read_mf4(args.file)
    tr = trace_of(rec)
    assert isinstance(tr, Trace)
    number = args.scenario or int(rec.meta.get("scenario", "1") or 1)
    out = args.out or args.file.parent
    out.mkdir(parents=True, exist_ok=True)
    stem = args.file.stem
    # a live recording is not a SIL run: its name and date head the figures
    source = f"live {args.file.name} {rec.meta.get('date', '')[:10]}".rstrip()
    if number == 3:
        t_switch = float(rec.meta.get("t_switch_s", "6"))
        sc = scenarios.harmonic_gust(0.0, float(rec.meta.get("gust_hz", "8.5")), t_switch,
                                     float(tr.t_s[-1]) if tr.t_s.size else 14.0)
        p13, p14 = out / f"{stem}_fig13.png", out / f"{stem}_fig14.png"
        plots.gla_figures(tr, sc, p13, p14, source=source)
        written = [p13, p14]
    else:
        sc = scenarios.full_stick() if number == 1 else scenarios.alternating()
        path = out / f"{stem}_fig{10 + number}.png"
        plots.tracking_figure(tr, sc, Config(), path, source=source)
        written = [path]
    for p in written:
        print(f"wrote {p}")
    return 0
