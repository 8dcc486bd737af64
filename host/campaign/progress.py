"""Progress on stderr: done/total, rate, ETA, failures. A bar redrawn in place on a
terminal; plain lines (at most one every few seconds) when stderr is a file or a pipe."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class Progress:
    def __init__(self, total: int, cached: int, stream: TextIO | None = None,
                 every_s: float = 5.0) -> None:
        self.total, self.cached = total, cached
        self.done, self.failed = cached, 0
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.every_s = 0.2 if self.tty else every_s
        self.t0 = time.monotonic()
        self._last = -1e9
        self._shown = -1

    def line(self) -> str:
        elapsed = time.monotonic() - self.t0
        computed = self.done - self.cached
        rate = computed / elapsed if elapsed > 0 else 0.0
        left = self.total - self.done
        eta = f"{left / rate:.0f} s" if rate > 0 else "?"
        text = (f"{self.done}/{self.total} cases ({self.cached} cached, {self.failed} failed) "
                f"{rate:.2f} cases/s ETA {eta}")
        if not self.tty:
            return f"campaign: {text}"
        width = 24
        fill = round(width * self.done / self.total) if self.total else width
        return f"\r[{'#' * fill}{'.' * (width - fill)}] {text}\x1b[K"

    def update(self, failed: bool, final: bool = False) -> None:
        if not final:
            self.done += 1
            self.failed += failed
        now = time.monotonic()
        if final or now - self._last >= self.every_s:
            if final and self.done == self._shown and not self.tty:
                return  # the last plain line already said it
            self._last, self._shown = now, self.done
            end = "\n" if final or not self.tty else ""
            print(self.line(), end=end, file=self.stream, flush=True)

    def finish(self) -> None:
        self.update(False, final=True)
