"""`--trace`: every signal at 1 kHz as CSV, a header of names with units, degrees at the edge."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import IO, TYPE_CHECKING

import numpy as np

from sewt import atomic
from sewt.host.sil.runner import Trace

if TYPE_CHECKING:
    from sewt.codegen.config import Config
    from sewt.host.recording import Recording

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
    """The CSV trace, written whole or not at all (sewt.atomic.write_kept: after the run, a
    path that cannot be written any more keeps the trace elsewhere and says where)."""
    cols = columns(tr)
    data = np.column_stack([c for _, c in cols])

    def rows(fh: IO[bytes]) -> None:
        text = io.TextIOWrapper(fh, encoding="utf-8", newline="")
        w = csv.writer(text)
        w.writerow([name for name, _ in cols])
        for row in data:
            w.writerow([f"{v:.9g}" for v in row])
        text.flush()
        text.detach()  # write_kept closes the file

    atomic.write_kept(path, rows, "trace")


def recording(tr: Trace, cfg: Config, scenario: int, meta: dict[str, str]) -> Recording:
    """The SIL run in the live recording's format (`sewt replay` reads both): the model's
    inputs as it saw them, its outputs and its state after each step, under the A2L's names,
    the step counter as the target counts (steps completed, this one included), and the
    parameter set as one write at the first step. The run starts from the model's reset
    state, so replay starts there too."""
    from datetime import UTC, datetime

    from sewt import __version__
    from sewt.codegen.chain import build_definitions
    from sewt.codegen.generate import definition_sha256, params_sha256
    from sewt.host.recording import COUNTER, ParamTable, Recording

    if tr.model_in is None or tr.model_state is None:
        raise ValueError("the SIL run was not made with record=True")
    defs = build_definitions(cfg)
    model = defs.model
    n = tr.t_s.size
    rec = Recording([COUNTER], {COUNTER: "count"},
                    {COUNTER: np.arange(1, n + 1, dtype=float)},
                    comments={COUNTER: "steps completed, this one included (as the target's "
                              "tm.step_counter)"}, dtypes={COUNTER: "uint32"})
    columns = [(model.inputs, tr.model_in), (model.states, tr.model_state)]
    for signals, values in columns:
        for i, s in enumerate(signals):
            _add(rec, s.name, s.unit, s.doc, values[:, i])
    for s in model.outputs:
        _add(rec, s.name, s.unit, s.doc, tr.model_out[s.name])
    rec.params = ParamTable([p.name for p in model.params], np.array([1], dtype=np.uint64),
                            np.array([model.param_values()], dtype=np.float64),
                            {p.name: p.unit for p in model.params},
                            {p.name: p.doc for p in model.params})
    rec.meta = {
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "source": "sil", "scenario": str(scenario), "initial_state": "reset",
        "definition_sha256": definition_sha256(defs), "params_sha256": params_sha256(model),
        "design": defs.design.name, "sewt_version": __version__, **meta,
    }
    return rec


def _add(rec: Recording, name: str, unit: str, doc: str, values: np.ndarray) -> None:
    rec.names.append(name)
    rec.units[name] = unit
    rec.comments[name] = doc
    rec.data[name] = np.asarray(values, dtype=np.float64)
