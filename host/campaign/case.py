"""One case on a worker: configuration and wing from the task, the library built (or reused
by definition hash) on the worker itself, the SIL run, one row back.

Nothing here assumes a shared filesystem: the task carries the configuration and the wing
parameters as data; the library is generated and compiled from the definitions into the
worker's own build folder ($SEWT_CAMPAIGN_BUILD, default build/sil under its working
directory, beside `sewt sil`'s libraries). A case never raises: a failure is a row with its error.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import math
import os
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from sewt.codegen.config import Config
from sewt.codegen.generate import definition_sha256
from sewt.host.campaign import scenario
from sewt.host.sil import metrics, runner
from sewt.host.wing.model import from_params
from sewt.host.wing.params import WingParams

# per thread: BlockInstances hold C state, so two threads of one worker never share one
_local = threading.local()


def build_root() -> Path:
    # the folder layout of `sewt sil` (runner.library_instances): a case and its reproducing
    # `sewt sil` run share one library
    return Path(os.environ.get("SEWT_CAMPAIGN_BUILD", "build/sil"))


def instances(cfg: Config) -> tuple[runner.Instances, str]:
    """The model and pwm_map of this configuration's library, and its definition hash.
    Built once per configuration per machine (a file lock keeps two worker processes from
    building the same folder at once), loaded once per thread."""
    from sewt.codegen.library import ModelLibrary
    from sewt.codegen.pipeline import Layout

    key = hashlib.sha256(cfg.model_dump_json().encode()).hexdigest()[:12]
    cache: dict[str, tuple[runner.Instances, str]] = _local.__dict__.setdefault("libs", {})
    if key not in cache:
        root = build_root() / key
        root.mkdir(parents=True, exist_ok=True)
        with open(root / "build.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            lib = ModelLibrary.ensure(cfg, Layout(root))
        cache[key] = ((lib.instance("model"), lib.instance("pwm_map")),
                      definition_sha256(lib.defs))
    return cache[key]


def worker_name() -> str:
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except (ImportError, ValueError):
        return f"pid:{os.getpid()}"


def check_finite(tr: runner.Trace) -> None:
    for name, x in tr.model_out.items():
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            k = int(bad[0])
            raise FloatingPointError(f"non-finite state: {name} = {float(x[k])!r} at t = "
                                     f"{tr.t_s[k]:.3f} s")


def accepted(m: dict[str, Any], sil_accepted: bool,
             accept: dict[str, dict[str, float]] | None) -> bool:
    """The spec's [accept] bounds, or the scenario's own acceptance without them."""
    if accept is None:
        return sil_accepted
    for key, rule in accept.items():
        value = m[key]
        if not (isinstance(value, int | float) and math.isfinite(value)
                and rule.get("min", -math.inf) <= value <= rule.get("max", math.inf)):
            return False
    return True


def failed_row(task: dict[str, Any], error: str | None) -> dict[str, Any]:
    """The row of a case before (or without) its results."""
    return {"case": task["case"], "case_hash": task["case_hash"], "scenario": task["scenario"],
            **task["params"], "accepted": False, "sil_accepted": None,
            "definition_hash": None, "metrics_json": None, "error": error, "wall_s": None,
            "worker": None}


def run_case(task: dict[str, Any]) -> dict[str, Any]:
    t0 = time.perf_counter()
    row = failed_row(task, None)
    try:
        cfg = Config.model_validate(task["config"])
        wing = from_params(WingParams.model_validate(task["wing"]), "campaign case")
        sc = scenario.build(task["scenario"], task["scenario_args"], wing.gust_amplitude_m_s)
        (model, pwm_map), row["definition_hash"] = instances(cfg)
        pwm_map.reset()  # runner.run resets the model; a fresh run starts both from init
        tr = runner.run(cfg, wing, sc, (model, pwm_map))
        check_finite(tr)
        m = metrics.compute(tr, sc, cfg)
        missing = [k for k in [*task["metrics"], *(task["accept"] or {})] if k not in m]
        if missing:
            raise KeyError(f"scenario {task['scenario']} returns no metric "
                           f"{', '.join(missing)}; it has: {', '.join(m)}")
        row["sil_accepted"] = bool(metrics.accepted(task["scenario"], m, cfg))
        row["accepted"] = accepted(m, row["sil_accepted"], task["accept"])
        row["metrics_json"] = json.dumps(m)
        row.update({f"metric.{k}": float(v) for k, v in m.items()
                    if isinstance(v, int | float) and not isinstance(v, bool)})
    except Exception as exc:  # a failing case is a row, never a crashed campaign
        row["error"] = f"{type(exc).__name__}: {exc}"
    row["wall_s"] = time.perf_counter() - t0
    row["worker"] = worker_name()
    return row
