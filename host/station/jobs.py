"""The station's long-running jobs, one at a time: an MDF4 recording started and stopped from
the page (host/recording.py, every measurement at 1 kHz from the live stream), and a paper
scenario run live with the logic of `sewt scenario run` (host/live_scenario.py), its
figures of merit shown beside the SIL's (`sewt sil N --json`)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import threading
from pathlib import Path
from typing import Any

import numpy as np

from sewt.errors import UserError
from sewt.host.station.control import Operator

NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")
LONGEST_S = 3600.0


class _Stop(Exception):
    pass


def _keep_partial(kept: list[Any], path: Path, meta: dict[str, str], exc: Exception,
                  complete: bool = False) -> None:
    """After an error: the samples taken so far to `path` (stopped early unless `complete`:
    the recording ended, what failed came after), and an error for the page that says
    where they are. Nothing taken: the error as it was."""
    from sewt.host.recording import write_mf4

    if not kept or not kept[0].samples:
        return
    rec = kept[0]
    rec.meta = dict(meta) if complete else {**meta, "stopped_early": "1"}
    first = (str(exc).splitlines() or [type(exc).__name__])[0]
    try:
        write_mf4(rec, path)
    except UserError as lost:
        raise UserError(f"{first}; {lost}") from exc
    raise UserError(f"{first}; the {rec.samples} samples taken are in {path}") from exc


class Jobs:
    def __init__(self, root: Path, operator: Operator, vwt: str = "127.0.0.1:20011") -> None:
        self.root, self.op, self.vwt = root, operator, vwt
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self.kind = ""  # "record" | "scenario" | ""
        self.detail = ""
        self.result: dict[str, Any] = {}

    def status(self) -> dict[str, Any]:
        return {"running": self.kind, "detail": self.detail, "result": self.result}

    def actions(self) -> dict[str, Any]:
        return {"record_start": lambda b: self.record_start(str(b.get("name", ""))),
                "record_stop": lambda b: self.record_stop(),
                "scenario": lambda b: self.scenario(int(b["number"]))}

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=10.0)

    def _busy(self) -> None:
        if self._thread is not None and self._thread.is_alive():
            raise UserError(f"a {self.kind} is running ({self.detail})")

    def _start(self, kind: str, detail: str, fn: Any) -> None:
        self.kind, self.detail, self.result = kind, detail, {}
        self._stop.clear()

        def body() -> None:
            try:
                fn()
            except _Stop:
                pass
            except Exception as exc:  # shown on the page, the station goes on
                self.result = {"error": (str(exc).splitlines() or [type(exc).__name__])[0]}
            finally:
                self.kind = ""

        self._thread = threading.Thread(target=body, name=f"station-{kind}", daemon=True)
        self._thread.start()

    # -- recording ---------------------------------------------------------------------------------

    def record_start(self, name: str) -> str:
        from sewt.host.recording import check_writable

        self._busy()
        if not NAME.match(name):
            raise UserError(f"recording name {name!r}: letters, digits, '_', '-', '.' "
                            "(up to 64)")
        path = self.root / "recordings" / f"{name}.mf4"
        check_writable(path)
        self._start("record", str(path), lambda: self._record(path))
        return f"recording to {path}"

    def record_stop(self) -> str:
        if self.kind != "record":
            raise UserError("no recording running")
        self._stop.set()
        assert self._thread is not None
        self._thread.join(timeout=30.0)
        return str(self.result.get("summary", self.result.get("error", "stopped")))

    def _record(self, path: Path) -> None:
        from sewt.host.recording import gap_report, measurements, record, run_metadata, write_mf4

        client = self.op.client
        kept: list[Any] = []

        def tick(_t: float) -> None:
            if self._stop.is_set():
                raise _Stop

        target = f"{self.op.target.host}:{self.op.target.xcp_port}"
        meta = run_metadata(self.root, target=target, station="1", name=path.stem)
        try:
            rec = record(client, measurements(client), LONGEST_S, on_tick=tick,
                         on_interrupt=kept.append)
        except _Stop:
            rec = kept[0]
        except Exception as exc:  # the link failed: what was taken is not lost
            _keep_partial(kept, path, meta, exc)
            raise
        rec.meta = meta
        write_mf4(rec, path)
        self.result = {"recording": str(path), "summary": f"wrote {path}: {gap_report(rec)}"}

    # -- scenarios ---------------------------------------------------------------------------------

    def scenario(self, number: int) -> str:
        if number not in (1, 2, 3, 4):
            raise UserError(f"scenario {number}: 1, 2, 3 or 4")
        self._busy()
        self._start("scenario", f"scenario {number}", lambda: self._scenario(number))
        return f"scenario {number} started"

    def _scenario(self, number: int) -> None:
        from sewt.host import live_scenario as live
        from sewt.host.recording import run_metadata, write_mf4
        from sewt.host.sil import scenarios
        from sewt.host.wing import load_wing

        amplitude = load_wing(None).gust_amplitude_m_s
        sc = scenarios.get(number, amplitude)
        out = self.root / f"scenario{number}.mf4"
        sil = _SilRun(self.root, number)  # meanwhile, in its own process
        meta = run_metadata(self.root, scenario=str(number), title=sc.title,
                            t_switch_s=f"{sc.t_switch_s:g}", gust_hz=f"{sc.gust_frequency_hz:g}")
        flight = live.Flight()

        def tick(t: float) -> None:
            if self._stop.is_set():
                raise _Stop
            self.detail = f"scenario {number}: {t:.1f} / {sc.duration_s:g} s"

        try:
            live.fly(self.op.client, sc, self.vwt, amplitude, tick,  # type: ignore[arg-type]
                     flight)
        except Exception as exc:
            _keep_partial([flight.rec] if flight.rec is not None else [], out, meta, exc,
                          flight.complete)
            raise
        rec = flight.rec
        rec.meta = meta
        write_mf4(rec, out)
        v = live.verdict(rec, sc)
        self.result = {"scenario": number, "title": sc.title, "accepted": v["accepted"],
                       "live": _plain(v["metrics"]), "sil": sil.result(),
                       "samples_lost": v["samples_lost"], "faults": v["faults"],
                       "recording": str(out)}


class _SilRun:
    """`sewt sil N --json` in a process of its own (its library in DIR/station-sil): the
    reference the live run's metrics are shown against."""

    def __init__(self, root: Path, number: int) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "sewt.host.cli", "sil", str(number), "--json",
             "--build-dir", str(root / "station-sil")],
            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)

    def result(self) -> dict[str, Any]:
        try:
            out, _ = self.proc.communicate(timeout=300)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return {"error": "the SIL did not finish in 300 s"}
        try:
            doc: dict[str, Any] = json.loads(out.strip().splitlines()[-1])
        except (IndexError, json.JSONDecodeError):
            return {"error": "the SIL gave no result"}
        return _plain(doc)


def _plain(doc: dict[str, Any]) -> dict[str, Any]:
    """Numbers the page can show (numpy scalars → float, NaN → None)."""
    out: dict[str, Any] = {}
    for k, v in doc.items():
        if isinstance(v, (bool, str)) or v is None:
            out[k] = v
        elif isinstance(v, (int, float, np.floating, np.integer)):
            f = float(v)
            out[k] = f if np.isfinite(f) else None
    return out
