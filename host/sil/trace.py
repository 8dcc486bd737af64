"""`--trace`: every signal at 1 kHz as CSV, a header of names with units, degrees at the edge."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from sewt.host.sil.runner import Trace

D = 180.0 / math.pi


def columns(tr: Trace) -> list[tuple[str, np.ndarray]]:
    cols = [
        ("time_s", tr.t_s),
        ("stick_roll_rate_deg_s", tr.stick_rad_s * D),
        ("phi_cmd_deg", tr["phi_cmd_rad"] * D),
        ("phi_ref_deg", tr["phi_ref_rad"] * D),
        ("phi_deg", tr["phi_rad"] * D),
        ("p_ref_deg_s", tr["phi_dot_ref_rad_s"] * D),
        ("p_deg_s", tr["p_rad_s"] * D),
        ("pdot_cmd_deg_s2", tr["pdot_cmd_ac_rad_s2"] * D),
        ("mx_cmd_wt_nm", tr["mx_cmd_wt_nm"]),
        ("mx_wt_nm", tr["mx_wt_nm"]),
    ]
    cols += [(f"flap{i}_cmd_deg", tr[f"flap{i}_cmd_rad"] * D) for i in range(1, 5)]
    cols += [("gust_m_s", tr.gust_m_s), ("gla_enable_1", tr.gla_enable),
             ("ctrl_enable_1", tr.ctrl_enable)]
    cols += [(f"flap{i}_applied_deg", tr.flap_applied_rad[:, i - 1] * D) for i in range(1, 5)]
    cols += [(f"acc{i}_m_s2", tr[f"acc{i}_m_s2"]) for i in range(1, 5)]
    cols += [("m_wr_x_nm", tr.m_wr_x_nm), ("m_wr_y_nm", tr.m_wr_y_nm),
             ("attitude_weight_1", tr["attitude_weight"])]
    return cols


def write(tr: Trace, path: Path) -> None:
    cols = columns(tr)
    data = np.column_stack([c for _, c in cols])
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow([name for name, _ in cols])
        for row in data:
            w.writerow([f"{v:.9g}" for v in row])
