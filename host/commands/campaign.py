"""sewt campaign SPEC.toml [--workers N] [--scheduler ADDRESS] [--out DIR] [--json]"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sewt import outputs, strict_json
from sewt.errors import UserError
from sewt.host.campaign import engine, spec


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "campaign", help="run an envelope sweep or Monte Carlo of the SIL on Dask",
        description="Expands SPEC.toml into cases (grids and seeded draws over config keys, "
        "wing parameters and scenario arguments), runs each as a SIL case on Dask "
        "distributed (an embedded LocalCluster, or --scheduler), writes one Parquet row per "
        "case to DIR/cases.parquet (cases already there are skipped), then DIR/report.html "
        "and PNGs. Exit 0 when every case ran (accepted or not), 1 when a case failed.",
    )
    p.add_argument("spec", type=Path, metavar="SPEC.toml", help="the campaign spec")
    p.add_argument("--workers", type=int, metavar="N",
                   help="worker processes of the embedded cluster (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on an existing Dask cluster, e.g. tcp://HOST:8786")
    p.add_argument("--out", type=outputs.directory, metavar="DIR",
                   help="results folder (default: build/campaign/<SPEC name>)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.workers is not None and args.scheduler is not None:
        raise UserError("--workers is for the embedded cluster; with --scheduler the "
                        "cluster's own workers run the cases")
    if args.workers is not None and not 1 <= args.workers <= 1024:
        raise UserError(f"--workers {args.workers}: expected 1..1024")
    s = spec.load(args.spec)
    out = args.out or Path("build") / "campaign" / args.spec.stem
    result = engine.run(s, out, args.workers, args.scheduler, sys.stderr)
    if args.json:
        print(strict_json.dumps({k: v for k, v in result.json().items()
                                 if k not in ("startup_s", "compute_s")}))
    else:
        print(f"{result.cases} cases: {result.computed} computed, {result.cached} cached, "
              f"{result.failed} failed; {result.accepted} accepted, {result.rejected} rejected")
        print(f"wrote {result.table}")
        print(f"wrote {result.report}")
    return 1 if result.failed else 0
