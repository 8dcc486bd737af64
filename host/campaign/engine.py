"""Run a campaign's cases on Dask distributed and collect them into the table.

The embedded engine is a LocalCluster of one single-threaded worker process per core;
`scheduler` runs on an existing cluster instead. Cases already in the table (by content
hash) are skipped; the rest are submitted with their hash as the Dask key, and each result
is written as it arrives, in batches (one Parquet part per batch). A worker that dies takes
its running cases with it: the scheduler gives them to another worker, and the table keeps
one row per hash whatever happens.
"""

from __future__ import annotations

import contextlib
import logging
import os
import time
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, TextIO

from sewt.errors import UserError
from sewt.host.campaign import case
from sewt.host.campaign.progress import Progress
from sewt.host.campaign.spec import Spec
from sewt.host.campaign.store import Store

# a part file per this many results or seconds, whichever comes first (what a SIGKILL of
# the campaign can cost: those cases run again on restart)
BATCH_ROWS = int(os.environ.get("SEWT_CAMPAIGN_BATCH_ROWS", "32"))
BATCH_S = 2.0


@dataclass
class Outcome:
    cases: int
    computed: int
    cached: int
    failed: int
    accepted: int
    rejected: int
    engine: str
    workers: int
    wall_s: float
    cases_per_s: float
    table: str
    report: str
    startup_s: float = 0.0  # cluster up and workers warm (imports), before the first case
    compute_s: float = 0.0  # first case submitted to the last result in

    def json(self) -> dict[str, Any]:
        return asdict(self)


@contextlib.contextmanager
def client_for(workers: int | None, scheduler: str | None) -> Iterator[Any]:
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as exc:
            raise UserError(f"--scheduler {scheduler}: cannot connect: {exc}") from None
        with client:
            client.wait_for_workers(1, timeout=60)
            yield client
        return
    n = workers or os.cpu_count() or 1
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                      dashboard_address=None, scheduler_port=0,
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        yield client


def _warm() -> None:
    """Imports on every worker before the clock of the first case starts."""
    import sewt.codegen.library
    import sewt.host.campaign.case  # noqa: F401


class _Batches:
    def __init__(self, store: Store) -> None:
        self.store, self.rows, self.t = store, [], time.monotonic()

    def add(self, row: dict[str, Any]) -> None:
        self.rows.append(row)
        if len(self.rows) >= BATCH_ROWS or time.monotonic() - self.t >= BATCH_S:
            self.flush()

    def flush(self) -> None:
        self.store.append(self.rows)
        self.rows, self.t = [], time.monotonic()


def compute(spec: Spec, store: Store, workers: int | None, scheduler: str | None,
            progress: TextIO | None = None) -> tuple[int, int, int, float, float]:
    """Run the cases not in the table yet. Returns (computed, cached, workers, startup_s,
    compute_s)."""
    from distributed import as_completed

    have = store.hashes()
    todo = [t for t in spec.tasks if t["case_hash"] not in have]
    cached = len(spec.tasks) - len(todo)
    bar = Progress(len(spec.tasks), cached, progress)
    if not todo:
        bar.finish()
        return 0, cached, 0, 0.0, 0.0
    t0 = time.perf_counter()
    with client_for(workers, scheduler) as client:
        client.run(_warm)
        n_workers = len(client.scheduler_info()["workers"])
        t1 = time.perf_counter()
        by_key = {f"sewt-case-{t['case_hash']}": t for t in todo}
        futures = client.map(case.run_case, todo, key=list(by_key))
        batches = _Batches(store)
        computed = 0
        try:
            for fut in as_completed(futures):
                try:
                    row = fut.result()
                except Exception as exc:  # KilledWorker: the case kills every worker
                    row = case.failed_row(by_key[fut.key], f"{type(exc).__name__}: {exc}")
                fut.release()
                batches.add(row)
                computed += 1
                bar.update(row["error"] is not None)
        finally:
            batches.flush()
        t2 = time.perf_counter()
    bar.finish()
    return computed, cached, n_workers, t1 - t0, t2 - t1


def run(spec: Spec, out: Path, workers: int | None = None, scheduler: str | None = None,
        progress: TextIO | None = None, report: bool = True) -> Outcome:
    t0 = time.perf_counter()
    store = Store(out)
    computed, cached, n_workers, startup_s, compute_s = compute(spec, store, workers,
                                                                scheduler, progress)
    store.compact()
    rows = rows_of(spec, store)
    report_path = ""
    if report:
        from sewt.host.campaign import report as html

        report_path = str(html.write(spec, rows, out))
    failed = sum(r["error"] is not None for r in rows)
    accepted = sum(bool(r["accepted"]) and r["error"] is None for r in rows)
    wall = time.perf_counter() - t0
    return Outcome(len(spec.tasks), computed, cached, failed, accepted,
                   len(rows) - failed - accepted, "dask", n_workers, wall,
                   computed / wall if wall > 0 else 0.0, str(store.table_path), report_path,
                   startup_s, compute_s)


def rows_of(spec: Spec, store: Store) -> list[dict[str, Any]]:
    """The spec's cases from the table, in the spec's order."""
    by_hash = {r["case_hash"]: r for r in store.read().to_pylist()}
    missing = [t["case"] for t in spec.tasks if t["case_hash"] not in by_hash]
    if missing:  # cannot happen unless the table was edited under us
        raise UserError(f"{store.table_path}: cases {missing[:5]} missing after the run")
    return [{**by_hash[t["case_hash"]], "case": t["case"]} for t in spec.tasks]
