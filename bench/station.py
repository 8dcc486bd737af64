#!/usr/bin/env python3
"""The operator station's page, measured in headless Chromium (issue 16): how often the
primary flight display redraws with a new sample (goal ≥ 30 Hz), and the display latency
from the target's step counter to the value on the page (goal ≤ 100 ms).

vwt + sewt-target + `sewt station` on loopback (tests/station_rig.py), the page open. The
update rate is the PFD's frame counter (`data-frames`: one frame per new sample drawn) over
`--seconds`. Latency, per probe: the step of the displayed sample (`data-step`) read from
the page, then the target's step counter read over XCP (the station's local API); latency =
(target step − displayed step) × Ts minus the time between the two reads (the XCP read's own
round trip is not the page's delay). The target's counter advances 1 per ms of the free run
(skipped periods do not count, so on a stalled machine this underestimates: the stalls are
reported as `station_target_skipped`).
usage: bench/station.py [--seconds S] [--probes N] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from bench.common import log  # noqa: E402

GOAL_HZ, GOAL_MS = 30.0, 100.0


def run(seconds: float = 10.0, probes: int = 100) -> dict[str, Any]:
    from station_rig import rig, station

    log("station: vwt + target + sewt station + headless Chromium")
    with tempfile.TemporaryDirectory(prefix="sewt-bench-station-") as tmp, \
            rig(Path(tmp)) as r, station(r) as st:
        return measure(r, st.url, seconds, probes)


def measure(r: Any, url: str, seconds: float, probes: int) -> dict[str, Any]:
    """On a running station (`r`: its rig, for the local API and the text port)."""
    from station_rig import browser, wait_for

    with browser() as ctx:
        page = ctx.new_page()
        page.goto(url)
        assert wait_for(lambda: page.get_attribute("#state", "data-state") == "DISARMED", 60)
        agent = r.agent()
        skipped0 = int(r.target()["skipped"] if "skipped" in r.target() else 0)
        time.sleep(2.0)  # charts built, history loaded
        f0, t0 = int(page.get_attribute("#pfd", "data-frames") or 0), time.monotonic()
        time.sleep(seconds)
        f1, t1 = int(page.get_attribute("#pfd", "data-frames") or 0), time.monotonic()
        rate = (f1 - f0) / (t1 - t0)
        lat: list[float] = []
        for _ in range(probes):
            a = time.monotonic()
            shown = float(page.get_attribute("#pfd", "data-step") or "nan")
            b = time.monotonic()
            now = agent.read("tm.step_counter")
            c = time.monotonic()
            lat.append((now - shown) * 1.0 - (c - b) * 1e3 / 2 - (b - a) * 1e3 / 2)
            time.sleep(0.05)
        skipped = int(r.target().get("skipped", 0)) - skipped0
    lat.sort()
    res = {"station_update_hz": round(rate, 1),
           "station_latency_ms_median": round(statistics.median(lat), 1),
           "station_latency_ms_p95": round(lat[int(0.95 * (len(lat) - 1))], 1),
           "station_latency_ms_max": round(lat[-1], 1),
           "station_target_skipped": skipped,
           "station_goal": f">= {GOAL_HZ:g} Hz, <= {GOAL_MS:g} ms"}
    log(f"station: {res}")
    return res


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--probes", type=int, default=100)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--url", help="a station already running (with --build-dir)")
    ap.add_argument("--build-dir", type=Path, help="its build folder (target.json)")
    args = ap.parse_args()
    if args.url:
        from station_rig import Rig

        session = json.loads((args.build_dir / "target.json").read_text())
        rig_ = Rig(args.build_dir, int(session["cmd_port"]), 0, None)  # type: ignore[arg-type]
        res = measure(rig_, args.url, args.seconds, args.probes)
    else:
        res = run(args.seconds, args.probes)
    print(json.dumps(res) if args.json else "\n".join(f"{k:30s} {v}" for k, v in res.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
