"""The shape every block shares: named signals with units and one discrete step function.

A block is `step(x, u, p) -> (x_next, y)` in CasADi SX at the fixed step Ts. States and
parameters are explicit vectors, so the generated C, the Python simulation and the tests
all evaluate the very same function.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field

import casadi as ca

_IDENT = re.compile(r"^[a-z][a-z0-9_]*$")


@dataclass(frozen=True)
class Signal:
    """One scalar signal; `name` is a C identifier ending in its unit (e.g. `phi_ref_rad`)."""

    name: str
    unit: str
    doc: str = ""
    initial: float = 0.0

    def __post_init__(self) -> None:
        if not _IDENT.match(self.name):
            raise ValueError(f"signal name {self.name!r} is not a lower-case C identifier")


class ParamRangeError(ValueError):
    """A parameter value outside its bounds; `param` says which, and from which config key."""

    def __init__(self, param: Param) -> None:
        super().__init__(f"parameter {param.name} = {param.value} outside "
                         f"[{param.lo}, {param.hi}]")
        self.param = param
        self.block = ""  # the block's name, where known


@dataclass(frozen=True)
class Param:
    """A tunable parameter: default value and the bounds a runtime write must respect.

    `key` is the configuration key the value comes from (`pilot.bank_limit_deg`; list items
    as `pwm.min_ns.0`), with value = config value × `per_key` (π/180 for a `_deg` key): the
    config's validation reads these bounds, so each bound is written once, here.
    """

    name: str
    unit: str
    value: float
    lo: float
    hi: float
    doc: str = ""
    key: str = ""
    per_key: float = 1.0

    def __post_init__(self) -> None:
        if not _IDENT.match(self.name):
            raise ValueError(f"parameter name {self.name!r} is not a lower-case C identifier")
        if not self.lo <= self.value <= self.hi:
            raise ParamRangeError(self)


@dataclass
class Block:
    name: str
    doc: str
    inputs: list[Signal]
    outputs: list[Signal]
    states: list[Signal]
    params: list[Param]
    function: ca.Function = field(repr=False)
    paper: str = ""
    # facts about what the block was built from (e.g. the wing's sha256), not generated
    meta: dict[str, str] = field(default_factory=dict, compare=False)

    @property
    def c_name(self) -> str:
        return f"sewt_{self.name}"

    def param_values(self) -> list[float]:
        return [p.value for p in self.params]

    def initial_state(self) -> list[float]:
        return [s.initial for s in self.states]


class Symbols:
    """Named SX symbols for one block, so that definitions read like the paper."""

    def __init__(self, signals: Sequence[Signal | Param], label: str) -> None:
        self.vector = ca.SX.sym(label, len(signals))
        self._by_name = {s.name: self.vector[i] for i, s in enumerate(signals)}

    def __getitem__(self, name: str) -> ca.SX:
        return self._by_name[name]


def make_function(
    name: str,
    x: Symbols,
    u: Symbols,
    p: Symbols,
    x_next: Sequence[ca.SX],
    y: Sequence[ca.SX],
) -> ca.Function:
    """Build the block's step function with the fixed signature (x, u, p) -> (x_next, y)."""
    return ca.Function(
        f"sewt_{name}_f",
        [x.vector, u.vector, p.vector],
        [_column(x_next), _column(y)],
        ["x", "u", "p"],
        ["x_next", "y"],
    )


def _column(items: Sequence[ca.SX]) -> ca.SX:
    return ca.vertcat(*items) if items else ca.SX(0, 1)


def clamp(value: ca.SX, lo: ca.SX, hi: ca.SX) -> ca.SX:
    return ca.fmin(ca.fmax(value, lo), hi)
