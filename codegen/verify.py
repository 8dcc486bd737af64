"""`sewt verify`: the generated C computes exactly what the CasADi definitions compute.

For the chained model and every block alone, the same input profile runs through the
shared library (cffi) and through CasADi's own evaluation of the same Function, and every
output and state of every step is compared by IEEE-754 bit pattern. No tolerance.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import casadi as ca
import numpy as np

from sewt.codegen.block import Block
from sewt.codegen.chain import Definitions
from sewt.codegen.library import BlockInstance, ModelLibrary
from sewt.codegen.profiles import (
    Profile,
    perturbed_params,
    random_block_profile,
    random_model_profile,
    scenario_profile,
)
from sewt.codegen.runner import RunnerInstance, RunnerLibrary

CHUNK = 10_000  # steps per CasADi mapaccum call: bounded memory, same arithmetic
REINIT_STEPS = 100  # steps run before initialize() is called again on the same instance
_ACCUMULATORS: dict[tuple[int, int], tuple[ca.Function, ca.Function]] = {}


def _mapaccum(block: Block, n: int) -> ca.Function:
    """Building a mapaccum costs far more than evaluating it: build each size once.
    The cache holds the step function too, so its id cannot be reused by another."""
    key = (id(block.function), n)
    cached = _ACCUMULATORS.get(key)
    if cached is None or cached[0] is not block.function:
        cached = (block.function, block.function.mapaccum(n))
        _ACCUMULATORS[key] = cached
    return cached[1]


@dataclass(frozen=True)
class Mismatch:
    block: str
    profile: str
    step: int
    signal: str
    c_value: float
    casadi_value: float
    count: int  # differing values in this profile

    def describe(self) -> str:
        return (
            f"block {self.block}, {self.profile}, step {self.step}, signal {self.signal}: "
            f"C {hex_bits(self.c_value)} vs CasADi {hex_bits(self.casadi_value)}"
        )


@dataclass
class Report:
    blocks: int = 0
    model_steps: int = 0
    signals: int = 0
    mismatch: Mismatch | None = None

    def line(self) -> str:
        head = f"{self.blocks} blocks, {self.model_steps} steps, {self.signals} signals"
        if self.mismatch is None:
            return f"bit-exact: {head}, 0 mismatches"
        m = self.mismatch
        return f"NOT bit-exact: {head}, {m.count} mismatches; first in {m.describe()}"


def hex_bits(value: float) -> str:
    bits = np.array([value], dtype=np.float64).view(np.uint64)[0]
    return f"0x{int(bits):016x} ({float(value)!r})"


def casadi_run(
    block: Block, x0: np.ndarray, u: np.ndarray, p: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """CasADi's own evaluation of the block over a profile: outputs and state after each step."""
    ys, xs = [], []
    x = x0
    for start in range(0, u.shape[0], CHUNK):
        part = u[start : start + CHUNK]
        n = part.shape[0]
        acc = _mapaccum(block, n)
        x_traj, y_traj = acc(x, part.T, np.repeat(p.reshape(-1, 1), n, axis=1))
        x_arr = np.asarray(ca.DM(x_traj)).reshape(len(block.states), n).T
        ys.append(np.asarray(ca.DM(y_traj)).reshape(len(block.outputs), n).T)
        xs.append(x_arr)
        if len(block.states):
            x = x_arr[-1]
    return np.vstack(ys), np.vstack(xs)


def first_mismatch(c: np.ndarray, ref: np.ndarray) -> tuple[int, int, int] | None:
    """(step, column, count) of the first differing bit pattern, or None."""
    diff = c.view(np.uint64) != ref.view(np.uint64)
    if not diff.any():
        return None
    step, col = np.argwhere(diff)[0]
    return int(step), int(col), int(diff.sum())


def check_profile(
    inst: BlockInstance | RunnerInstance, profile: Profile, x0: np.ndarray, p: np.ndarray
) -> Mismatch | None:
    block = inst.block
    inst.reset()
    inst.set_state(x0)
    inst.set_params(p)
    y_c, x_c = inst.run_with_states(profile.inputs)
    y_ref, x_ref = casadi_run(block, x0, profile.inputs, p)
    names = [*inst.outputs, *(f"x.{s}" for s in inst.states)]  # x.: a state
    got = np.hstack([y_c, x_c])
    want = np.hstack([y_ref, x_ref])
    hit = first_mismatch(got, want)
    if hit is None:
        return None
    step, col, count = hit
    return Mismatch(
        block.name, profile.name, step, names[col], got[step, col], want[step, col], count
    )


def chain_signals(defs: Definitions, profile: Profile) -> dict[str, np.ndarray]:
    """Every named signal of the chain over a profile, from CasADi's evaluation."""
    model = defs.model
    y, _ = casadi_run(model, np.array(model.initial_state()), profile.inputs,
                      np.array(model.param_values()))
    columns = {s.name: profile.inputs[:, i] for i, s in enumerate(model.inputs)}
    columns.update({s.name: y[:, i] for i, s in enumerate(model.outputs)})
    columns["mz_ac_nm"] = np.zeros(profile.inputs.shape[0])
    return columns


def _defaults_differ(inst: BlockInstance | RunnerInstance, got_p: np.ndarray,
                     got_x: np.ndarray, profile: str, step: int) -> Mismatch | None:
    """The first parameter or state that is not the definitions' default, bit for bit."""
    block = inst.block
    got = np.concatenate([got_p, got_x]).reshape(1, -1)
    want = np.array([*block.param_values(), *block.initial_state()]).reshape(1, -1)
    names = [*(f"p.{n}" for n in inst.params), *(f"x0.{n}" for n in inst.states)]
    hit = first_mismatch(got, want)
    if hit is None:
        return None
    _, col, count = hit
    return Mismatch(block.name, profile, step, names[col], got[0, col], want[0, col], count)


def check_defaults(inst: BlockInstance | RunnerInstance) -> Mismatch | None:
    """The C defaults (parameter values, initial state) are the definitions' own bits."""
    inst.reset()
    return _defaults_differ(inst, inst.get_params(), inst.get_state(), "defaults", 0)


def defaults_after_use(
    inst: BlockInstance | RunnerInstance, x0: np.ndarray, p: np.ndarray, u: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Parameters and state of an instance that ran `u` from (x0, p), was put back at x0 and
    then initialized."""
    if isinstance(inst, RunnerInstance):
        return inst.defaults_after_use(x0, p, u)
    inst.reset()
    inst.set_state(x0)
    inst.set_params(p)
    inst.run(u)
    # the state set anew after the run: a block that parks its state while not engaged
    # (codegen/blocks: bumpless engagement) would hand initialize() its initial state already
    inst.set_state(x0)
    inst.reset()
    return inst.get_params(), inst.get_state()


def check_reinitialized(
    inst: BlockInstance | RunnerInstance, profile: Profile, x0: np.ndarray, p: np.ndarray
) -> Mismatch | None:
    """`initialize()` on a USED instance (state moved, parameters changed) gives the
    definitions' defaults bit for bit, not only on fresh zeroed memory."""
    got_p, got_x = defaults_after_use(inst, x0, p, profile.inputs)
    return _defaults_differ(inst, got_p, got_x, f"initialize after {profile.name}",
                            profile.inputs.shape[0])


def _block_inputs(block: Block, name: str, columns: dict[str, np.ndarray]) -> Profile:
    """The inputs a block sees inside the chain."""
    return Profile(name, np.column_stack([columns[s.name] for s in block.inputs]))


def verify(
    lib: ModelLibrary | RunnerLibrary,
    steps: int = 100_000,
    seed: int = 1,
    progress: Callable[[str], None] = lambda _msg: None,
) -> Report:
    defs = lib.defs
    rng = np.random.default_rng(seed)
    report = Report()
    scenarios = [scenario_profile(defs, s) for s in (1, 2, 3)]
    for block, runs in _plan(defs, scenarios, steps, rng):
        inst = lib.instance("model" if block is defs.model else block.name)
        report.blocks += 1
        report.signals += len(block.outputs) + len(block.states)
        n_steps = 0
        bad_default = check_defaults(inst)
        if bad_default is not None:
            report.mismatch = bad_default
            return report
        for profile, x0, p in runs:
            progress(f"{block.name}: {profile.name}, {profile.inputs.shape[0]} steps")
            bad = check_profile(inst, profile, x0, p)
            n_steps += profile.inputs.shape[0]
            if bad is not None:
                report.mismatch = bad
                if block is defs.model:
                    report.model_steps = n_steps
                return report
        if block is defs.model:
            report.model_steps = n_steps
        profile, x0, p = runs[-1]  # random state, perturbed parameters
        used = Profile(profile.name, profile.inputs[:REINIT_STEPS])
        bad = check_reinitialized(inst, used, x0, p)
        if bad is not None:
            report.mismatch = bad
            return report
    return report


Run = tuple[Profile, np.ndarray, np.ndarray]


def _plan(
    defs: Definitions, scenarios: list[Profile], steps: int, rng: np.random.Generator
) -> Iterator[tuple[Block, list[Run]]]:
    """What to run: model over the scenarios and `steps` random steps (half of them with
    perturbed parameters); each block alone over its in-chain scenario inputs and random
    inputs from a random state."""
    model = defs.model
    x0, p0 = np.array(model.initial_state()), np.array(model.param_values())
    half = steps // 2
    runs: list[Run] = [(s, x0, p0) for s in scenarios]
    runs.append((random_model_profile(defs, half, rng), x0, p0))
    runs.append(
        (random_model_profile(defs, steps - half, rng), x0, perturbed_params(model, rng))
    )
    yield model, runs
    per_block = max(1000, min(steps, 20_000))
    in_chain = [(s.name, chain_signals(defs, s)) for s in scenarios]
    for block in defs.blocks.values():
        bx0 = np.array(block.initial_state())
        bp0 = np.array(block.param_values())
        b_runs: list[Run] = [
            (_block_inputs(block, name, cols), bx0, bp0) for name, cols in in_chain
            if all(s.name in cols for s in block.inputs)  # the wing is outside the chain
        ]
        if block.name == "wing":  # the tunnel's wing: the inputs the tunnel gives it
            from sewt.codegen.blocks.wing import tunnel_profile

            b_runs.append((Profile("tunnel", tunnel_profile(defs.config, per_block, rng)),
                           bx0, bp0))
        x_rand = rng.normal(0, 0.5, len(block.states))
        b_runs.append((random_block_profile(block, per_block, rng), x_rand, bp0))
        b_runs.append(
            (random_block_profile(block, per_block, rng), x_rand, perturbed_params(block, rng))
        )
        yield block, b_runs
