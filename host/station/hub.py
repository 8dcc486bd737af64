"""The station's live stream: one DAQ list of every measurement on the supervising session's
link, fanned out to whoever needs samples — the web page (latest values, a decimated
history for the strip charts), the station's own recordings and scenarios, and the one-shot
verbs' DAQ requests on the local API (`sewt record`, `sewt monitor`). pyxcp serves one DAQ
list per link: the station takes it once and shares it, instead of refusing the verbs.

A pump thread drains the DAQ collector every PUMP_S. When the session's link changes (the
keeper re-established it, or took it back), the DAQ list is started again on the new link.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections import deque
from dataclasses import dataclass, field

from sewt.errors import UserError
from sewt.host.recording import COUNTER
from sewt.host.supervising import SupervisingSession
from sewt.host.xcp_client import DaqStream, XcpClient

PUMP_S = 0.01
HISTORY_S = 60.0
DECIMATE_STEPS = 10  # the charts get every 10th step: 100 Hz
VIEW_PRESCALER = 5  # pages only: every 5th step (200 Hz) is plenty, at a fifth of the cost


@dataclass
class Subscription:
    """A verb's or a recording's share of the stream: `rows`/`timestamps` grow like pyxcp's
    collector's, only with the columns asked for (the consumer deletes what it took)."""

    header: list[str]
    cols: list[int] | None = None  # in the running list; None until a list holds them
    rows: list[list[float]] = field(default_factory=list)
    timestamps: list[int] = field(default_factory=list)

    def stop(self) -> None:
        """The DaqStream policy's stop(): the hub drops the subscription in unsubscribe()."""


class LiveHub:
    """`base`: the signals always streamed (the page's panel and default charts); names the
    page adds and every subscription's names join the list, which is restarted with the new
    set (a list of all 158 measurements at 1 kHz is ~6 DTO packets a step: a Python master on
    a loaded machine falls behind it and its answers queue behind the DTOs — so the full list
    runs only while a recording needs it)."""

    def __init__(self, session: SupervisingSession, base: list[str]) -> None:
        self.session = session
        self.names = [s.name for s in session.a2l.signals.values() if s.kind == "MEASUREMENT"]
        self.base = [n for n in dict.fromkeys([COUNTER, *base]) if n in self.names]
        self.extra: list[str] = []  # added by name on a page
        self.header: list[str] = []  # pyxcp's column order of the running list
        self.latest: dict[str, float] = {}
        self.latest_at = 0.0  # time.monotonic() of the newest sample
        self.samples = 0
        self.history: deque[tuple[int, dict[str, float]]] = deque(
            maxlen=int(HISTORY_S * 1000 / DECIMATE_STEPS))
        self._seq = 0
        self._last_kept = -1e18
        self._subs: list[Subscription] = []
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._client: XcpClient | None = None
        self._stream: DaqStream | None = None
        self._slot = contextlib.ExitStack()
        self._thread = threading.Thread(target=self._run, name="station-daq", daemon=True)
        self.error = ""
        self.prescaler = 0
        self.restarts = 0
        self._rate_mark = (time.monotonic(), 0)
        self._rate = 0.0

    # -- lifecycle -------------------------------------------------------------------------------

    def start(self) -> None:
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=3.0)
        self._stop_daq()

    def wanted(self) -> list[str]:
        with self._lock:
            names = [*self.base, *self.extra, *(n for s in self._subs for n in s.header)]
        return list(dict.fromkeys(names))

    def add(self, names: list[str]) -> None:
        """Signals a page charts beyond the base set (kept while the station runs)."""
        with self._lock:
            self.extra += [n for n in names if n in self.names and n not in self.extra
                           and n not in self.base]

    def _prescaler(self) -> int:
        """1 kHz while anyone takes the samples (recordings, verbs); else the view rate."""
        with self._lock:
            return 1 if self._subs else VIEW_PRESCALER

    def _start_daq(self, client: XcpClient, names: list[str], prescaler: int) -> None:
        self._slot.enter_context(self.session.daq_slot())
        try:
            stream = client.start_daq(names, prescaler=prescaler)
        except BaseException:
            self._slot.close()
            raise
        with self._lock:
            self._client, self._stream = client, stream
            self.header = stream.header
            self.prescaler = prescaler
            index = {n: k for k, n in enumerate(stream.header)}
            for sub in self._subs:
                if prescaler == 1 and all(n in index for n in sub.header):
                    sub.cols = [index[n] for n in sub.header]
        self.restarts += 1
        self.error = ""

    def _stop_daq(self) -> None:
        client, stream = self._client, self._stream
        self._client = self._stream = None
        if client is not None and stream is not None:
            with contextlib.suppress(Exception):  # the link may be what went away
                client.stop_daq(stream)
            self._pump_rows(stream)  # what arrived before the stop
        self._slot.close()

    def _run(self) -> None:
        while not self._stop.wait(PUMP_S):
            try:
                client = self.session.client
            except UserError as exc:  # no link right now (hand-over, target away)
                self.error = str(exc)
                continue
            names, prescaler = self.wanted(), self._prescaler()
            if (client is not self._client or set(names) != set(self.header)
                    or prescaler != self.prescaler):
                self._stop_daq()
                try:
                    self._start_daq(client, names, prescaler)
                except Exception as exc:  # retried at the next pump
                    self.error = f"DAQ: {(str(exc).splitlines() or [type(exc).__name__])[0]}"
                    time.sleep(0.5)
                    continue
            assert self._stream is not None
            self._pump_rows(self._stream)

    def _pump_rows(self, stream: DaqStream) -> None:
        policy = stream.policy
        n = len(policy.rows)  # the DAQ thread appends; take what is there now
        if n == 0:
            return
        rows, stamps = policy.rows[:n], policy.timestamps[:n]
        del policy.rows[:n], policy.timestamps[:n]
        header = stream.header
        k_step = header.index(COUNTER)
        with self._lock:
            for sub in self._subs:
                if sub.cols is not None:
                    cols = sub.cols
                    sub.rows.extend([r[c] for c in cols] for r in rows)
                    sub.timestamps.extend(stamps)
            for r in rows:
                if r[k_step] >= self._last_kept + DECIMATE_STEPS or r[k_step] < self._last_kept:
                    self._last_kept = r[k_step]
                    self._seq += 1
                    self.history.append((self._seq, dict(zip(header, r, strict=True))))
            newest = max(rows, key=lambda r: r[k_step])
            self.latest = dict(zip(header, newest, strict=True))
            self.latest_at = time.monotonic()
            self.samples += n

    def rate_hz(self) -> float:
        """DAQ samples a second, over the last second or so."""
        now = time.monotonic()
        t0, n0 = self._rate_mark
        if now - t0 >= 1.0:
            self._rate = (self.samples - n0) / (now - t0)
            self._rate_mark = (now, self.samples)
        return round(self._rate, 1)

    # -- consumers -------------------------------------------------------------------------------

    def subscribe(self, names: list[str], timeout_s: float = 10.0) -> DaqStream:
        """A DaqStream of `names` (each an A2L measurement) from the first sample of a list
        that holds them all (the list is restarted with them if it does not)."""
        unknown = [n for n in names if n not in self.names]
        if unknown:
            raise UserError(f"not an A2L measurement: {', '.join(unknown)}")
        sub = Subscription(list(names))
        with self._lock:
            if (self._stream is not None and self.prescaler == 1
                    and all(n in self.header for n in names)):
                sub.cols = [self.header.index(n) for n in names]
            self._subs.append(sub)
        end = time.monotonic() + timeout_s
        while sub.cols is None:
            if time.monotonic() > end:
                self.unsubscribe(DaqStream(sub.header, sub))
                raise UserError(f"the station's live stream did not start ({self.error})")
            time.sleep(0.01)
        return DaqStream(sub.header, sub)

    def unsubscribe(self, stream: DaqStream) -> None:
        with self._lock, contextlib.suppress(ValueError):
            self._subs.remove(stream.policy)

    def snapshot(self, names: list[str]) -> dict[str, float]:
        with self._lock:
            return {n: self.latest[n] for n in names if n in self.latest}

    def since(self, seq: int, names: list[str]) -> tuple[int, list[list[float | None]]]:
        """The decimated rows after `seq` (rows of `names`, None where a signal was not
        streamed yet); with seq < 0 the whole history."""
        with self._lock:
            out = [[d.get(n) for n in names] for s, d in self.history if s > seq]
            return self._seq, out
