"""Recordings of the live target: every measurement at 1 kHz over XCP DAQ, into MDF4.

The time axis is the target's own step counter (`tm.step_counter` × Ts): a skipped period
on the target (an overrun) is a step that did not happen, not a lost sample; a gap in the
counter between two DAQ samples is a sample lost on the way, and is counted and reported.
"""

from __future__ import annotations

import contextlib
import csv
import io
import math
import os
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import IO, Any
from xml.sax.saxutils import escape, unescape

import numpy as np

from sewt import atomic
from sewt.errors import UserError
from sewt.host.xcp_client import XcpClient

COUNTER = "tm.step_counter"
DAQ_TIME = "daq_timestamp_ns"  # the target's own DAQ timestamp, beside the step-based axis
TS_S = 1e-3
DIMENSIONLESS = "1"  # the unit written for a channel without one: dimensionless, declared
ACTIVE = "_active"   # a parameter as the model used it at the step (A2L measurement NAME_active)
# numpy dtype of each A2L datatype: counters stay integers in the files
DTYPES = {"UBYTE": "uint8", "SBYTE": "int8", "UWORD": "uint16", "SWORD": "int16",
          "ULONG": "uint32", "SLONG": "int32", "A_UINT64": "uint64", "A_INT64": "int64",
          "FLOAT32_IEEE": "float32", "FLOAT64_IEEE": "float64"}
STEP_GROUP = "sewt-target step_1kHz DAQ"
PARAM_GROUP = "parameter writes"
PARAM_STEP = "param_write_step"
MASTER = 2  # MDF4 channel type of a group's time axis


@dataclass
class ParamTable:
    """Every parameter write with the step at which it took effect: row i is the whole
    active parameter set from step `steps[i]` (a target step counter value) on; row 0 is
    the set at the first recorded step."""

    names: list[str]
    steps: np.ndarray                    # (rows,) step counter values, increasing
    values: np.ndarray                   # (rows, len(names)) float64
    units: dict[str, str] = field(default_factory=dict)
    comments: dict[str, str] = field(default_factory=dict)

    def at(self, step: int) -> np.ndarray:
        """The parameter set the model used at `step`."""
        i = int(np.searchsorted(self.steps, step, side="right")) - 1
        return self.values[max(i, 0)]


@dataclass
class Recording:
    names: list[str]
    units: dict[str, str]
    data: dict[str, np.ndarray]          # by name, one value per sample
    meta: dict[str, str] = field(default_factory=dict)
    comments: dict[str, str] = field(default_factory=dict)
    dtypes: dict[str, str] = field(default_factory=dict)  # numpy dtype; float64 if absent
    params: ParamTable | None = None

    @property
    def t_s(self) -> np.ndarray:
        c = self.data[COUNTER]
        return (c - c[0]) * TS_S if c.size else c

    @property
    def samples(self) -> int:
        return int(self.data[COUNTER].size)

    def gaps(self) -> tuple[int, int]:
        """(gaps, samples lost): places where the step counter jumps by more than 1."""
        d = np.diff(self.data[COUNTER])
        jumps = d[d != 1]
        return int(jumps.size), int(np.sum(np.maximum(jumps - 1, 0)))


def measurements(client: XcpClient) -> list[str]:
    """Every MEASUREMENT of the A2L, the step counter first."""
    names = [s.name for s in client.a2l.signals.values() if s.kind == "MEASUREMENT"]
    names.sort(key=lambda n: n != COUNTER)
    return names


@dataclass
class LiveCount:
    """Samples and gaps counted on the fly (monitor: nothing is kept)."""

    samples: int = 0
    gaps: int = 0
    lost: int = 0
    last: float | None = None

    def add(self, counters: Sequence[float]) -> None:
        for c in counters:
            if self.last is not None and c != self.last + 1:
                self.gaps += 1
                self.lost += max(int(c - self.last) - 1, 0)
            self.last = c
            self.samples += 1


def record(client: XcpClient, names: Sequence[str], seconds: float,
           on_tick: Callable[[float], None] | None = None, tick_s: float = 0.02,
           keepalive_s: float = 0.1,
           live: Callable[[dict[str, float], LiveCount], None] | None = None,
           keep: bool = True,
           on_interrupt: Callable[[Recording], None] | None = None) -> Recording:
    """DAQ of `names` on the step event for `seconds`; `on_tick(t)` runs every `tick_s`
    (t from the start) — how `scenario run` moves the stick and switches while recording.
    `live(latest, count)` gets the newest sample by name each tick; with `keep` False the
    samples are only counted (gaps too) and dropped. GET_STATUS every `keepalive_s` keeps
    the target's link supervision satisfied. If the recording stops early (an error, ^C),
    `on_interrupt` gets every sample taken so far before the error goes on."""
    names = list(names)
    if COUNTER not in names:
        names.insert(0, COUNTER)
    sigs = [client.a2l[n] for n in names]
    stream = client.start_daq(names)
    policy, header = stream.policy, stream.header
    start = time.monotonic()
    last_keepalive = start
    count = LiveCount()
    try:
        while (now := time.monotonic()) < start + seconds:
            if on_tick is not None:
                on_tick(now - start)
            if live is not None or not keep:
                _live_step(policy.rows, header, count, live, keep)
            if now - last_keepalive >= keepalive_s:
                _keepalive(client)
                last_keepalive = now
            time.sleep(min(tick_s, max(0.0, start + seconds - time.monotonic())))
        client.stop_daq(stream)  # inside: a link that fails here still keeps the samples
    except BaseException:
        with contextlib.suppress(Exception):  # the link may be what failed
            client.stop_daq(stream)
        if keep and on_interrupt is not None:
            on_interrupt(_collect(policy, header, names, sigs, client))
        raise
    if not keep:
        _live_step(policy.rows, header, count, None, keep)
        return Recording(names, {s.name: s.unit for s in sigs},
                         {n: np.zeros(0) for n in names},
                         {"samples": str(count.samples), "gaps": str(count.gaps),
                          "lost": str(count.lost)})
    return _collect(policy, header, names, sigs, client)


def _collect(policy: Any, header: list[str], names: list[str], sigs: Sequence[Any],
             client: XcpClient | None = None) -> Recording:
    """The samples by name, in step order, with the DAQ timestamps, each channel's unit,
    description and integer type from the A2L, and the parameter writes."""
    raw = policy.rows[:]  # a snapshot: after an error the receiver thread may still append
    stamps = list(getattr(policy, "timestamps", []))[: len(raw)]
    raw = raw[: len(stamps)] if stamps else raw
    rows = np.asarray(raw, dtype=float).reshape(-1, len(header))
    order: np.ndarray = (np.argsort(rows[:, header.index(COUNTER)], kind="stable") if rows.size
                         else np.zeros(0, dtype=int))
    data = {n: rows[order, header.index(n)] if rows.size else np.zeros(0) for n in names}
    units = {s.name: s.unit for s in sigs}
    comments = {s.name: getattr(s, "doc", "") for s in sigs}
    dtypes = {s.name: DTYPES.get(s.datatype, "float64") for s in sigs}
    out_names = list(names)
    if stamps:
        out_names.insert(1, DAQ_TIME)
        data[DAQ_TIME] = np.asarray(stamps, dtype=np.uint64)[order].astype(float)
        units[DAQ_TIME] = "ns"
        comments[DAQ_TIME] = ("the target's DAQ timestamp of the sample (XCP, 1 us "
                              "resolution, as ns; unwrapped by the master)")
        dtypes[DAQ_TIME] = "uint64"
    rec = Recording(out_names, units, data, comments=comments, dtypes=dtypes)
    if client is not None:
        rec.params = params_from_active(rec, client.a2l)
    return rec


def params_from_active(rec: Recording, a2l: Any) -> ParamTable | None:
    """The parameter writes, from the per-step `NAME_active` measurements: a row where any
    parameter's bit pattern changes (a commit that took effect at that step)."""
    names = [n[: -len(ACTIVE)] for n in rec.names
             if n.endswith(ACTIVE) and n[: -len(ACTIVE)] in a2l.signals]
    if not names or rec.samples == 0:
        return None
    values = np.column_stack([rec.data[n + ACTIVE] for n in names])
    bits = values.view(np.uint64)
    change = np.flatnonzero(np.any(bits[1:] != bits[:-1], axis=1)) + 1
    rows = np.concatenate([[0], change]).astype(int)
    sigs = [a2l.signals[n] for n in names]
    return ParamTable(names, rec.data[COUNTER][rows].astype(np.uint64), values[rows].copy(),
                      {s.name: s.unit for s in sigs},
                      {s.name: getattr(s, "doc", "") for s in sigs})


def _keepalive(client: XcpClient) -> None:
    """GET_STATUS; a lost answer is not an error (the next one will do): the link timeout
    is several keep-alive periods."""
    from pyxcp.types import XcpTimeoutError

    try:
        client.status()
    except XcpTimeoutError:
        pass


def _live_step(rows: list[list[float]], header: list[str], count: LiveCount,
               live: Callable[[dict[str, float], LiveCount], None] | None, keep: bool) -> None:
    n = len(rows)  # the receiver thread appends; take what is there now
    if n == 0:
        return
    k = header.index(COUNTER)
    if not keep:
        count.add([r[k] for r in rows[:n]])
    if live is not None:
        live(dict(zip(header, rows[n - 1], strict=True)), count)
    if not keep:
        del rows[:n]


def run_metadata(build_dir: Path, **extra: str) -> dict[str, str]:
    """Definition hash, design name, date: what makes a recording traceable."""
    import json

    # live: the first sample's state is where replay starts (host/replay.py)
    meta = {"date": datetime.now(UTC).isoformat(timespec="seconds"), "source": "live",
            "initial_state": "recorded"}
    path = build_dir / "gen" / "manifest.json"
    if path.is_file():
        doc: dict[str, Any] = json.loads(path.read_text())
        meta["definition_sha256"] = str(doc.get("definition_sha256", ""))
        meta["params_sha256"] = str(doc.get("params_sha256", ""))
        meta["design"] = str((doc.get("design") or {}).get("name", ""))
        meta["sewt_version"] = str(doc.get("sewt_version", ""))
    meta.update(extra)
    return meta


def _header_comment(meta: dict[str, str]) -> str:
    props = "".join(f'<e name="{escape(k)}">{escape(v)}</e>' for k, v in meta.items())
    return (f"<HDcomment><TX>sewt recording of the live target</TX>"
            f"<common_properties>{props}</common_properties></HDcomment>")


def check_writable(path: Path) -> None:
    """UserError unless a file can be created at `path`: asked before a recording starts,
    not after it. Missing folders are made when the file is written, not now (nothing is
    left behind when the recording then fails for another reason): the nearest existing
    folder must be one, and writable."""
    if path.is_dir():
        raise UserError(f"{path}: is a directory (give a file name)")
    folder = path.parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    if not folder.is_dir():
        raise UserError(f"{path}: cannot write there ({folder} is not a directory)")
    if folder != path.parent:
        if not os.access(folder, os.W_OK | os.X_OK):
            raise UserError(f"{path}: cannot write there ({folder} is not writable)")
        return
    try:
        probe = atomic.temporary_beside(path)
        probe.touch(exist_ok=False)
        probe.unlink()
    except OSError as exc:
        raise UserError(f"{path}: cannot write there ({exc.strerror or exc})") from None


def _write_beside(path: Path, write: Callable[[IO[bytes]], None]) -> Path:
    """Write into a temporary file beside `path`, then rename it to `path`: an existing file
    is replaced only by a complete one. If that fails, the temporary (or, when even that
    could not be made, one in the system's temporary folder) is kept and the error says
    where: a recording never loses the data it has."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = atomic.temporary_beside(path, path.suffix)
        fh = tmp.open("xb")
    except OSError:
        fd, name = tempfile.mkstemp(prefix=f"sewt-{path.stem}-", suffix=path.suffix)
        tmp, fh = Path(name), os.fdopen(fd, "wb")
    try:
        with fh:
            write(fh)
        _publish(tmp, path)
    except OSError as exc:
        raise UserError(f"{path}: cannot write the recording ({exc.strerror or exc}); it is "
                        f"kept in {tmp}") from None
    return path


def unit_of(unit: str) -> str:
    return unit or DIMENSIONLESS


def _comment(name: str, doc: str) -> str:
    return doc or name


def _typed(values: np.ndarray, dtype: str) -> np.ndarray:
    if dtype.startswith(("uint", "int")):
        return np.asarray(values).astype(dtype)
    return np.asarray(values, dtype=dtype)


def _master_comment(mdf: Any, group: int, text: str) -> None:
    mdf.groups[group].channels[0].comment = text


def _publish(tmp: Path, path: Path) -> None:
    """The last step of a write: the complete temporary becomes the file (a test seam)."""
    os.replace(tmp, path)


def write_mf4(rec: Recording, path: Path) -> Path:
    """MDF4: the samples on the step-based time axis (units, descriptions, integer counters
    as integers, float64 bit patterns as they are), the parameter writes in a group of their
    own, the metadata in the header."""
    from asammdf import MDF, Signal

    if rec.samples == 0:
        raise UserError("nothing recorded: no DAQ sample arrived")
    mdf = MDF(version="4.10")
    t = rec.t_s
    signals = [Signal(_typed(rec.data[n], rec.dtypes.get(n, "float64")), t, name=n,
                      unit=unit_of(rec.units.get(n, "")),
                      comment=_comment(n, rec.comments.get(n, "")))
               for n in rec.names]
    mdf.append(signals, comment=STEP_GROUP)
    _master_comment(mdf, 0, f"time from the first recorded step: ({COUNTER} - first) * "
                    f"{TS_S:g} s (the target's step counter, not the host's clock)")
    if rec.params is not None:
        _append_params(mdf, rec.params, rec.data[COUNTER][0])
    mdf.header.comment = _header_comment(rec.meta)
    try:
        return _write_beside(path, lambda fh: mdf.save(fh, overwrite=True))
    finally:
        mdf.close()


def _append_params(mdf: Any, table: ParamTable, first_step: float) -> None:
    from asammdf import Signal

    t = (table.steps.astype(float) - first_step) * TS_S
    sigs = [Signal(table.steps.astype(np.uint64), t, name=PARAM_STEP, unit="step",
                   comment=f"the {COUNTER} value of the first step that used this row's "
                   "parameter set (row 0: the set at the first recorded step)")]
    sigs += [Signal(np.asarray(table.values[:, i], dtype=np.float64), t, name=n,
                    unit=unit_of(table.units.get(n, "")),
                    comment=_comment(n, table.comments.get(n, "")))
             for i, n in enumerate(table.names)]
    mdf.append(sigs, comment=PARAM_GROUP)
    _master_comment(mdf, len(mdf.groups) - 1, "time of the step at which the write took "
                    "effect, on the recording's step-based axis")


def write_csv(rec: Recording, path: Path) -> Path:
    """One header row, `name [unit]` per cell, so any CSV reader takes it as it is."""
    def rows(fh: IO[bytes]) -> None:
        text = io.TextIOWrapper(fh, encoding="utf-8", newline="")
        t = rec.t_s
        w = csv.writer(text)
        w.writerow(["t_s [s]", *(f"{n} [{unit_of(rec.units.get(n, ''))}]" for n in rec.names)])
        cols = [_typed(rec.data[n], rec.dtypes.get(n, "float64")) for n in rec.names]
        for k in range(rec.samples):
            w.writerow([f"{t[k]:.3f}", *(_csv_value(c[k]) for c in cols)])
        text.flush()
        text.detach()  # the caller closes the file

    return _write_beside(path, rows)


def _csv_value(v: Any) -> str:
    return str(int(v)) if isinstance(v, np.integer) else repr(float(v))


def read_mf4(path: Path) -> Recording:
    """A recording back from MDF4 (names, units, comments, types, samples, parameter
    writes, header metadata)."""
    import re

    from asammdf import MDF

    if not path.is_file():
        raise UserError(f"{path}: no such recording")
    try:
        mdf = MDF(path)
    except Exception as exc:  # asammdf raises many kinds for a file that is not MDF
        raise UserError(f"{path}: not an MDF4 file ({exc})") from None
    try:
        rec = _read_groups(mdf)
        comment = str(mdf.header.comment or "")
    finally:
        mdf.close()
    rec.meta = {unescape(k): unescape(v)
                for k, v in re.findall(r'<e name="([^"]*)">([^<]*)</e>', comment)}
    if COUNTER not in rec.data:
        raise UserError(f"{path}: no {COUNTER} channel (not a sewt recording)")
    return rec


def _read_groups(mdf: Any) -> Recording:
    rec = Recording([], {}, {})
    for gi, group in enumerate(mdf.groups):
        is_params = str(group.channel_group.comment or "") == PARAM_GROUP
        chans = [(ci, ch) for ci, ch in enumerate(group.channels)
                 if ch.channel_type != MASTER and ch.name not in ("time", "t")]
        if is_params:
            rec.params = _read_params(mdf, gi, chans)
            continue
        for ci, ch in chans:
            if ch.name in rec.data:
                continue
            sig = mdf.get(ch.name, gi, ci)
            rec.names.append(ch.name)
            rec.units[ch.name] = str(sig.unit or "")
            rec.comments[ch.name] = str(sig.comment or "")
            rec.dtypes[ch.name] = str(sig.samples.dtype)
            rec.data[ch.name] = np.asarray(sig.samples, dtype=float)
    return rec


def _read_params(mdf: Any, gi: int, chans: list[tuple[int, Any]]) -> ParamTable:
    steps = np.zeros(0, dtype=np.uint64)
    names, cols, units, comments = [], [], {}, {}
    for ci, ch in chans:
        sig = mdf.get(ch.name, gi, ci)
        if ch.name == PARAM_STEP:
            steps = np.asarray(sig.samples, dtype=np.uint64)
            continue
        names.append(ch.name)
        cols.append(np.asarray(sig.samples, dtype=np.float64))
        units[ch.name] = str(sig.unit or "")
        comments[ch.name] = str(sig.comment or "")
    values = np.column_stack(cols) if cols else np.zeros((steps.size, 0))
    return ParamTable(names, steps, values, units, comments)


def gap_report(rec: Recording) -> str:
    gaps, lost = rec.gaps()
    span = int(rec.data[COUNTER][-1] - rec.data[COUNTER][0]) + 1 if rec.samples else 0
    return (f"{rec.samples} samples over {span} steps ({rec.samples * TS_S:.3f} s), "
            f"{lost} lost in {gaps} gaps (step counter check)")


def rms_about_mean(x: np.ndarray) -> float:
    return float(np.std(x)) if x.size else math.nan
