"""A campaign's scenario: the paper's scenario builders with any of their arguments set.

`scenario.<argument>` keys of a spec are the keyword arguments of these builders (gust
frequency and amplitude, switch-on time, duration, stick rate ...). A scenario number the
SIL knows but this table does not runs with its defaults only.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any

from sewt.errors import UserError
from sewt.host.sil import scenarios
from sewt.host.sil.scenarios import Scenario

FACTORIES: dict[int, Callable[..., Scenario]] = {
    1: scenarios.full_stick,
    2: scenarios.alternating,
    3: scenarios.harmonic_gust,
}
# `sewt sil` flags that set a builder argument (for the reproduce command of a case)
SIL_FLAGS = {(3, "amplitude_m_s"): "--gust-amplitude", (3, "frequency_hz"): "--gust-hz"}


def known(number: int) -> bool:
    try:
        scenarios.get(number, 0.5)
    except UserError:
        return False
    return True


def scenario_args(number: int) -> list[str]:
    fn = FACTORIES.get(number)
    return list(inspect.signature(fn).parameters) if fn else []


def build(number: int, args: dict[str, Any], wing_gust_amplitude_m_s: float) -> Scenario:
    """The scenario as `sewt sil N` builds it (scenarios.get), with `args` set on top."""
    if number == 3:  # as scenarios.get: the gust amplitude defaults to the wing file's
        args = {"amplitude_m_s": wing_gust_amplitude_m_s, **args}
    if not args:
        return scenarios.get(number, wing_gust_amplitude_m_s)
    return FACTORIES[number](**args)
