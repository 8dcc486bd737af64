"""The live terminal view of the target: attitude indicator, references and actuals,
moments, flaps, supervisor, TET/overruns, DAQ freshness. Plain text, degrees at the edge."""

from __future__ import annotations

import math
from collections.abc import Mapping

from sewt.host.link import fault_names, state_name

D = 180.0 / math.pi
SIGNALS = ["tm.state", "tm.faults", "tm.step_counter", "tm.tet_ns", "tm.tet_max_ns",
           "tm.tet_sum_ns", "tm.overruns", "tm.skipped_periods", "tm.daq_fresh",
           "tm.daq_age_steps", "tm.host_link_lost", "phi_rad", "p_rad_s", "phi_ref_rad",
           "phi_dot_ref_rad_s", "phi_cmd_rad", "stick_roll_rate_rad_s", "mx_cmd_wt_nm",
           "mx_wt_nm", "mx_ac_nm", "flap1_cmd_rad", "flap2_cmd_rad", "flap3_cmd_rad",
           "flap4_cmd_rad", "tm.flap1_rad", "tm.flap2_rad", "tm.flap3_rad", "tm.flap4_rad",
           "ctrl_enable", "gla_enable"]
# `sewt fly` and `sewt monitor` fit an 80x24 terminal: the horizon and the 11 text lines
# side by side, then a blank line and the key help (issue 14).
COLUMNS, ROWS = 80, 24
WIDTH, HEIGHT = 21, 11


def horizon(phi_rad: float, width: int = WIDTH, height: int = HEIGHT) -> list[str]:
    """An artificial horizon seen from the cockpit: the horizon line tilts opposite to the
    bank (right wing down: the line rises on the left); sky ' ', ground '.', wings '-o-'."""
    rows = [[" "] * width for _ in range(height)]
    cx, cy = width // 2, height // 2
    slope = math.tan(max(-80.0, min(80.0, -phi_rad * D)) / D) * 0.5  # cells are ~2:1
    for x in range(width):
        y_line = cy - slope * (x - cx)
        for y in range(height):
            if y > y_line + 0.5:
                rows[y][x] = "."
            elif abs(y - y_line) <= 0.5:
                rows[y][x] = "="
    for x in range(cx - 4, cx + 5):
        rows[cy][x] = "-"
    rows[cy][cx] = "o"
    return ["|" + "".join(r) + "|" for r in rows]


def frame(v: Mapping[str, float], tet_mean_us: float | None = None) -> str:
    """One screen from the latest values (SI, by A2L name)."""
    deg = {k: v[k] * D for k in v if k.endswith(("_rad", "_rad_s"))}
    state = state_name(v["tm.state"])
    faults = fault_names(int(v["tm.faults"]))
    fresh = "fresh" if v["tm.daq_fresh"] else "STALE"
    link = "LOST" if v["tm.host_link_lost"] else "ok"
    mean = f" mean {tet_mean_us:.1f}" if tet_mean_us is not None else ""
    left = horizon(v["phi_rad"])
    right = [
        f"state {state:<9} faults {faults}",
        f"ctrl {int(v['ctrl_enable'])}  gla {int(v['gla_enable'])}  "
        f"stick {deg['stick_roll_rate_rad_s']:+7.2f} °/s",
        f"Φ    {deg['phi_rad']:+8.2f}°   ref {deg['phi_ref_rad']:+8.2f}°   "
        f"cmd {deg['phi_cmd_rad']:+8.2f}°",
        f"p    {deg['p_rad_s']:+8.2f}°/s ref {deg['phi_dot_ref_rad_s']:+8.2f}°/s",
        f"Mx   WT {v['mx_wt_nm']:+8.3f}  cmd {v['mx_cmd_wt_nm']:+8.3f}  "
        f"AC {v['mx_ac_nm']:+9.2f} N·m",
        "flap cmd " + " ".join(f"{deg[f'flap{i}_cmd_rad']:+6.2f}" for i in range(1, 5)) + " °",
        "flap out " + " ".join(f"{deg[f'tm.flap{i}_rad']:+6.2f}" for i in range(1, 5)) + " °",
        f"TET {v['tm.tet_ns'] / 1e3:6.1f} µs{mean} max {v['tm.tet_max_ns'] / 1e3:.1f}",
        f"overruns {int(v['tm.overruns'])}  skipped {int(v['tm.skipped_periods'])}",
        f"DAQ {fresh} (age {int(v['tm.daq_age_steps'])} steps)",
        f"host link {link}  step {int(v['tm.step_counter'])}",
    ]
    lines = [f"{a}  {b}"[:COLUMNS] for a, b in zip(left, right, strict=True)]
    return "\n".join(lines)


class TetMean:
    """Mean TET between two frames: d(tet_sum) / d(steps)."""

    def __init__(self) -> None:
        self.last: tuple[float, float] | None = None

    def update(self, v: Mapping[str, float]) -> float | None:
        now = (v["tm.tet_sum_ns"], v["tm.step_counter"])
        mean = None
        if self.last is not None and now[1] > self.last[1]:
            mean = (now[0] - self.last[0]) / (now[1] - self.last[1]) / 1e3
        self.last = now
        return mean
