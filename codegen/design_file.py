"""The inner-loop design file: a discrete state-space controller K = [K_r K_y] and its story.

JSON, so engineers can read and diff it and floats round-trip exactly (Python writes the
shortest repr that reads back to the same double). Format `sewt-inner-loop-design/1`:

    {"format": "sewt-inner-loop-design/1", "name": str, "placeholder": bool,
     "description": str, "ts_s": 0.001,
     "inputs":  ["mx_cmd_wt_nm", "mx_wt_nm", "acc1_m_s2", ..., "acc4_m_s2"],
     "outputs": ["flap1_cmd_rad", ..., "flap4_cmd_rad"],
     "gla_inputs": ["acc1_m_s2", ...],          # gated by the GLA switch
     "a": [[...]], "b": [[...]], "c": [[...]], "d": [[...]],   # x+ = a x + b u, y = c x + d u
     "metadata": {...}}                          # gamma, mu, margins, plant hash, weights ...
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sewt import atomic
from sewt.errors import UserError
from sewt.paths import DESIGNS

FORMAT = "sewt-inner-loop-design/1"
INPUTS = ["mx_cmd_wt_nm", "mx_wt_nm", "acc1_m_s2", "acc2_m_s2", "acc3_m_s2", "acc4_m_s2"]
OUTPUTS = ["flap1_cmd_rad", "flap2_cmd_rad", "flap3_cmd_rad", "flap4_cmd_rad"]
PLACEHOLDER = DESIGNS / "placeholder_inner_loop.json"


@dataclass
class Design:
    name: str
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    ts_s: float
    placeholder: bool = False
    description: str = ""
    gla_inputs: list[str] = field(default_factory=lambda: INPUTS[2:])
    metadata: dict[str, Any] = field(default_factory=dict)
    sha256: str = ""

    @property
    def order(self) -> int:
        return int(self.a.shape[0])

    def to_json(self) -> str:
        doc = {
            "format": FORMAT,
            "name": self.name,
            "placeholder": self.placeholder,
            "description": self.description,
            "ts_s": self.ts_s,
            "inputs": INPUTS,
            "outputs": OUTPUTS,
            "gla_inputs": self.gla_inputs,
            "a": self.a.tolist(),
            "b": self.b.tolist(),
            "c": self.c.tolist(),
            "d": self.d.tolist(),
            "metadata": self.metadata,
        }
        return json.dumps(doc, indent=1) + "\n"

    def save(self, path: str | Path) -> None:
        """Whole or not at all; after a synthesis of minutes, a path that cannot be written
        any more keeps the design elsewhere and the UserError says where."""
        data = self.to_json().encode("utf-8")
        atomic.write_kept(Path(path), lambda fh: fh.write(data), "design file")


def resolve(name_or_path: str) -> Path:
    """A bare name picks a shipped design (`codegen/designs/<name>_inner_loop.json`)."""
    if "/" not in name_or_path and not name_or_path.endswith(".json"):
        return DESIGNS / f"{name_or_path}_inner_loop.json"
    return Path(name_or_path)


def load_design(name_or_path: str, ts_s: float) -> Design:
    path = resolve(name_or_path)
    if not path.is_file():
        raise UserError(f"{path}: inner-loop design file not found (inner_loop.design_file)")
    raw = path.read_bytes()
    try:
        doc = json.loads(raw)
    except json.JSONDecodeError as exc:
        raise UserError(f"{path}:{exc.lineno}: not valid JSON: {exc.msg}") from None
    return _validate(path, doc, ts_s, hashlib.sha256(raw).hexdigest())


def _validate(path: Path, doc: Any, ts_s: float, sha: str) -> Design:
    def fail(msg: str) -> UserError:
        return UserError(f"{path}: {msg}")

    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise fail(f"'format' must be {FORMAT!r}")
    for key in ("inputs", "outputs"):
        want = INPUTS if key == "inputs" else OUTPUTS
        if doc.get(key) != want:
            raise fail(f"'{key}' must be {want}, got {doc.get(key)}")
    gla = doc.get("gla_inputs", INPUTS[2:])
    if not set(gla) <= set(INPUTS[2:]):
        raise fail(f"'gla_inputs' may only name accelerations {INPUTS[2:]}, got {gla}")
    if doc.get("ts_s") != ts_s:
        raise fail(f"'ts_s' is {doc.get('ts_s')}, the configured step is {ts_s}")
    mats = {}
    for key in "abcd":
        try:
            m = np.array(doc[key], dtype=float)
        except (KeyError, ValueError, TypeError):
            raise fail(f"'{key}' must be a matrix of numbers") from None
        if m.size == 0:
            m = m.reshape(0, 0)
        if m.ndim != 2 or not np.all(np.isfinite(m)):
            raise fail(f"'{key}' must be a finite 2-D matrix")
        mats[key] = m
    n = mats["a"].shape[0]
    nu, ny = len(INPUTS), len(OUTPUTS)
    shapes = {"a": (n, n), "b": (n, nu), "c": (ny, n), "d": (ny, nu)}
    for key, shape in shapes.items():
        m = mats[key]
        if m.size == 0 and 0 in shape:
            mats[key] = np.zeros(shape)
        elif m.shape != shape:
            raise fail(f"'{key}' has shape {m.shape}, expected {shape} for order {n}")
    if n and np.max(np.abs(np.linalg.eigvals(mats["a"]))) >= 1.0:
        raise fail("the controller is not stable: an eigenvalue of 'a' is on or outside the unit "
                   "circle")
    return Design(
        name=str(doc.get("name", path.stem)),
        placeholder=bool(doc.get("placeholder", False)),
        description=str(doc.get("description", "")),
        ts_s=ts_s,
        gla_inputs=list(gla),
        metadata=dict(doc.get("metadata", {})),
        sha256=sha,
        **mats,
    )


def stated_plant(design: Design) -> Any:
    """The wing the design says it was made for (metadata plant_source; relative paths from
    the repository root, where `sewt design` writes them from), else the shipped stand-in."""
    from sewt.host.wing.model import load_wing
    from sewt.paths import ROOT

    source = design.metadata.get("plant_source")
    if not source:
        return load_wing()
    path = Path(source)
    if not path.is_absolute() and not path.exists():
        path = ROOT / path
    if not path.is_file():
        raise UserError(f"design '{design.name}': its plant {source} (metadata.plant_source) "
                        "is not found: give the wing or pass --allow-unstable-design")
    return load_wing(path)


def check_closed_loop(design: Design, source: str = "") -> float:
    """UserError unless the discrete 1 kHz inner loop (ZOH wing with its delay, one sample
    for the DAQ mean / computation) is stable with the design's stated plant — the check
    `sewt design` makes (codegen/synthesis/analysis.discrete_loop). Returns the spectral
    radius."""
    from sewt.codegen.synthesis.analysis import discrete_loop
    from sewt.codegen.synthesis.lti import SS

    wing = stated_plant(design)
    kd = SS(design.a, design.b, design.c, design.d, design.ts_s)
    stable, rho = discrete_loop(wing, kd)
    if not stable:
        raise UserError(f"{source or design.name}: the discrete inner loop "
                        f"with its plant {Path(wing.source).name} is unstable (spectral radius "
                        f"{rho:.4g} >= 1); refused (--allow-unstable-design to generate anyway)")
    return rho
