"""`sewt replay`: the post-test proof that what the target computed was the verified model.

A recording (live: `sewt record`, `sewt scenario run`; software-in-the-loop: `sewt sil N
--record`) carries, per step, the model's inputs as the model saw them, its outputs and its
state after the step, and, as a table, every parameter write with the step it took effect.
Replay runs the current CasADi definitions (CasADi's own evaluation) and the generated
library over those inputs, from the recorded start, and compares every output and every
state with the recorded ones by IEEE-754 bit pattern.

Where the state before a step comes from:
* the first replayed step: the model's reset state (`initial_state = reset`, the SIL), or
  the state recorded after the first sample (`recorded`, live: that sample is the start);
* afterwards: each engine's own state from the previous step (the trajectory is replayed,
  not re-seeded), except after a model reset on the target (`tm.resets` counts them: the
  reset state again) and after a gap in the step counter (steps not in the recording: the
  sample after the gap is the new start; a gap is reported and is not a proof).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sewt.errors import UserError

if TYPE_CHECKING:
    from sewt.codegen.block import Block
    from sewt.host.recording import Recording

RESETS = "tm.resets"


@dataclass(frozen=True)
class Mismatch:
    step: int     # the target's step counter
    signal: str   # an output, or a state (`x.NAME`)
    engine: str   # "casadi" | "library"
    recorded: float
    replayed: float

    def line(self) -> str:
        from sewt.codegen.verify import hex_bits

        return (f"replay mismatch at step {self.step}, signal {self.signal}: recorded "
                f"{hex_bits(self.recorded)}, {self.engine} {hex_bits(self.replayed)}")


@dataclass
class Segment:
    """Consecutive samples replayed from one start state with one parameter set."""

    first: int          # sample index of the first replayed step
    last: int           # one past the last
    x0: np.ndarray | None  # None: continue from the previous segment's replayed state
    p: np.ndarray


@dataclass
class ReplayResult:
    steps: int
    signals: int
    mismatch: Mismatch | None
    gaps: int = 0
    steps_missing: int = 0
    resets: int = 0
    param_writes: int = 0
    engines: list[str] = field(default_factory=lambda: ["casadi", "library"])
    params_at_start_sha256: str = ""  # the target's hash of the set at the first step
    params_at_start_default: bool = False  # ... equal to the build's default set's

    def line(self) -> str:
        if self.mismatch is not None:
            return self.mismatch.line()
        if self.gaps:
            return (f"replay incomplete: {self.steps} steps bit-exact, {self.gaps} gaps "
                    f"({self.steps_missing} steps not in the recording)")
        return f"replay bit-exact: {self.steps} steps, {self.signals} signals, 0 mismatches"

    def doc(self) -> dict[str, Any]:
        m = self.mismatch
        return {
            "bit_exact": m is None and self.gaps == 0, "steps": self.steps,
            "signals": self.signals, "mismatches": 0 if m is None else 1, "gaps": self.gaps,
            "steps_missing": self.steps_missing, "resets": self.resets,
            "param_writes": self.param_writes, "engines": self.engines,
            "params_at_start_sha256": self.params_at_start_sha256,
            "params_at_start_default": self.params_at_start_default,
            "first_mismatch": None if m is None else {
                "step": m.step, "signal": m.signal, "engine": m.engine,
                "recorded": _bits(m.recorded), "replayed": _bits(m.replayed)},
        }


def _bits(v: float) -> str:
    return f"0x{int(np.array([v], dtype=np.float64).view(np.uint64)[0]):016x}"


def check_definitions(path: Path, rec: Recording, current: str, config: str) -> None:
    """Exit 2 unless the recording was made with the definitions replay would use."""
    recorded = rec.meta.get("definition_sha256", "")
    if not recorded:
        raise UserError(f"{path}: no definition_sha256 in the header (not a sewt recording)")
    if recorded != current:
        raise UserError(f"{path}: recorded with definitions {recorded}, the current "
                        f"definitions ({config}) are {current}: not replayed (give the "
                        "--config the recording was made with)")


def _columns(path: Path, rec: Recording, names: Sequence[str], what: str) -> np.ndarray:
    missing = [n for n in names if n not in rec.data]
    if missing:
        raise UserError(f"{path}: no channel {missing[0]!r} ({what} of the model; "
                        f"{len(missing)} missing): not a replayable recording")
    return np.column_stack([np.asarray(rec.data[n], dtype=np.float64) for n in names])


def _params(path: Path, rec: Recording, model: Block) -> tuple[np.ndarray, np.ndarray]:
    """(steps, values) of the parameter writes, columns in the model's parameter order."""
    table = rec.params
    names = [p.name for p in model.params]
    if table is None:
        raise UserError(f"{path}: no parameter writes in the recording: not replayable")
    missing = [n for n in names if n not in table.names]
    if missing:
        raise UserError(f"{path}: parameter {missing[0]!r} of the model is not in the "
                        "recording's parameter writes: not replayable")
    cols = [table.names.index(n) for n in names]
    return np.asarray(table.steps, dtype=np.int64), table.values[:, cols]


def plan(rec: Recording, x_init: np.ndarray, states: np.ndarray, p_steps: np.ndarray,
         p_values: np.ndarray) -> tuple[list[Segment], int, int, int]:
    """Segments to replay, and (gaps, steps missing, resets) found on the way."""
    from sewt.host.recording import COUNTER

    c = np.asarray(rec.data[COUNTER]).astype(np.int64)
    resets = np.asarray(rec.data[RESETS]).astype(np.int64) if RESETS in rec.data else None
    from_reset = rec.meta.get("initial_state", "recorded") == "reset"
    start = 0 if from_reset else 1

    def p_at(step: int) -> np.ndarray:
        i = int(np.searchsorted(p_steps, step, side="right")) - 1
        return p_values[max(i, 0)]

    segments: list[Segment] = []
    gaps = missing = n_resets = 0
    i = start
    x0: np.ndarray | None = x_init if from_reset else states[0]
    while i < c.size:
        if i > 0 and c[i] != c[i - 1] + 1:  # steps not recorded: restart after this sample
            gaps += 1
            missing += max(int(c[i] - c[i - 1]) - 1, 0)
            x0 = states[i]
            i += 1
            continue
        if i > 0 and resets is not None and resets[i] != resets[i - 1]:
            n_resets += 1
            x0 = x_init  # the target reset the model before this step
        j = i + 1
        p = p_at(int(c[i]))
        while (j < c.size and c[j] == c[j - 1] + 1
               and (resets is None or resets[j] == resets[j - 1])
               and np.array_equal(p_at(int(c[j])).view(np.uint64), p.view(np.uint64))):
            j += 1
        segments.append(Segment(i, j, x0, p))
        x0 = None
        i = j
    return segments, gaps, missing, n_resets


def _casadi(model: Block, segments: list[Segment], u: np.ndarray, n_states: int
            ) -> tuple[np.ndarray, np.ndarray]:
    from sewt.codegen.verify import casadi_run

    y = np.full((u.shape[0], len(model.outputs)), np.nan)
    x = np.full((u.shape[0], n_states), np.nan)
    state = np.zeros(n_states)
    for seg in segments:
        if seg.x0 is not None:
            state = seg.x0
        ys, xs = casadi_run(model, state, u[seg.first:seg.last], seg.p)
        y[seg.first:seg.last], x[seg.first:seg.last] = ys, xs
        state = xs[-1]
    return y, x


def _library(inst: Any, segments: list[Segment], u: np.ndarray, n_outputs: int,
             n_states: int) -> tuple[np.ndarray, np.ndarray]:
    y = np.full((u.shape[0], n_outputs), np.nan)
    x = np.full((u.shape[0], n_states), np.nan)
    inst.reset()
    for seg in segments:
        if seg.x0 is not None:
            inst.set_state(seg.x0)
        inst.set_params(seg.p)
        ys, xs = inst.run_with_states(u[seg.first:seg.last])
        y[seg.first:seg.last], x[seg.first:seg.last] = ys, xs
    return y, x


def replay(path: Path, rec: Recording, model: Block, library: Any | None) -> ReplayResult:
    """Replay `rec` through CasADi (and `library`, a generated-library instance of the
    model, unless None) and compare by bit pattern. The definitions are checked before."""
    from sewt.host.recording import COUNTER

    u = _columns(path, rec, [s.name for s in model.inputs], "input")
    y_rec = _columns(path, rec, [s.name for s in model.outputs], "output")
    x_rec = _columns(path, rec, [s.name for s in model.states], "state")
    p_steps, p_values = _params(path, rec, model)
    x_init = np.array(model.initial_state(), dtype=np.float64)
    segments, gaps, missing, resets = plan(rec, x_init, x_rec, p_steps, p_values)
    if not segments:
        raise UserError(f"{path}: {rec.samples} sample(s), no step to replay (a live "
                        "recording's first sample is its start)")
    rows = np.concatenate([np.arange(s.first, s.last) for s in segments]) if segments \
        else np.zeros(0, dtype=int)
    names = [*(s.name for s in model.outputs), *(f"x.{s.name}" for s in model.states)]
    want = np.hstack([y_rec, x_rec])[rows]
    engines = {"casadi": _casadi(model, segments, u, x_rec.shape[1])}
    if library is not None:
        engines["library"] = _library(library, segments, u, y_rec.shape[1], x_rec.shape[1])
    steps = np.asarray(rec.data[COUNTER]).astype(np.int64)[rows]
    first: Mismatch | None = None
    for engine, (y, x) in engines.items():
        got = np.hstack([y, x])[rows]
        diff = got.view(np.uint64) != want.view(np.uint64)
        if not diff.any():
            continue
        k, col = (int(v) for v in np.argwhere(diff)[0])
        if first is None or steps[k] < first.step:
            first = Mismatch(int(steps[k]), names[col], engine, float(want[k, col]),
                             float(got[k, col]))
    from sewt.codegen.target_reference import params_sha256

    start_hash = params_sha256([p.name for p in model.params], p_values[0])
    return ReplayResult(int(rows.size), len(names), first, gaps, missing, resets,
                        max(int(p_steps.size) - 1, 0), list(engines), start_hash,
                        start_hash == rec.meta.get("params_sha256"))
