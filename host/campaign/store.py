"""The campaign table: Parquet, one row per case, written so that nothing is lost.

Rows arrive in batches; each batch becomes one part file, written under a temporary name,
fsynced and renamed into DIR/parts/ (a rename is atomic: a killed campaign leaves whole
parts only). Reading unions DIR/cases.parquet and the parts and keeps the first row of
each case hash, so a part written twice (killed between compaction and cleanup, a case
repeated by a retry) still gives each case exactly once. `compact` folds the parts into
cases.parquet at the end of a run.
"""

from __future__ import annotations

import os
import time
import uuid
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

COLUMN_TYPES = {"case": pa.int64(), "case_hash": pa.string(), "scenario": pa.int64(),
                "accepted": pa.bool_(), "sil_accepted": pa.bool_(),
                "definition_hash": pa.string(), "metrics_json": pa.string(),
                "error": pa.string(), "wall_s": pa.float64(), "worker": pa.string()}


class Store:
    def __init__(self, out: Path) -> None:
        self.out = out
        self.parts = out / "parts"
        self.table_path = out / "cases.parquet"

    def _files(self) -> list[Path]:
        parts = sorted(self.parts.glob("part-*.parquet")) if self.parts.is_dir() else []
        return ([self.table_path] if self.table_path.is_file() else []) + parts

    def read(self) -> pa.Table:
        tables = [pq.read_table(f) for f in self._files()]
        if not tables:
            return pa.table({"case_hash": pa.array([], pa.string())})
        table = pa.concat_tables(tables, promote_options="permissive")
        first: dict[str, int] = {}
        for i, h in enumerate(table.column("case_hash").to_pylist()):
            first.setdefault(h, i)
        return table.take(sorted(first.values()))

    def hashes(self) -> set[str]:
        return {h for f in self._files()
                for h in pq.read_table(f, columns=["case_hash"]).column(0).to_pylist()}

    def append(self, rows: list[dict[str, Any]]) -> Path | None:
        if not rows:
            return None
        self.parts.mkdir(parents=True, exist_ok=True)
        name = f"part-{time.time_ns():020d}-{uuid.uuid4().hex[:8]}.parquet"
        table = pa.Table.from_pylist(rows)
        for col, kind in COLUMN_TYPES.items():  # an all-null batch still has the right types
            if col in table.column_names and table.schema.field(col).type != kind:
                i = table.column_names.index(col)
                table = table.set_column(i, col, table.column(col).cast(kind))
        return _write_atomic(table, self.parts / name)

    def compact(self) -> None:
        """Fold the parts into cases.parquet; the parts go only after it is in place."""
        parts = [f for f in self._files() if f != self.table_path]
        if not parts:
            return
        table = self.read()
        _write_atomic(table.sort_by("case") if "case" in table.column_names else table,
                      self.table_path)
        for f in parts:
            f.unlink()


def _write_atomic(table: pa.Table, path: Path) -> Path:
    tmp = path.with_name(f".tmp-{uuid.uuid4().hex}-{path.name}")
    pq.write_table(table, tmp)
    with open(tmp, "rb") as f:
        os.fsync(f.fileno())
    os.replace(tmp, path)
    return path
