"""The `--json` outputs as strict JSON (RFC 8259): a figure that is undefined or unbounded
(an overshoot over a zero amplitude, a trade beyond its search range) is `null`.

Python's json writes such floats as `Infinity`/`NaN`, which Python reads back but jq,
JavaScript's JSON.parse and most other parsers refuse, for the whole document: a user's CI
that pipes `sewt analyze --json` into jq would fail on one undefined figure.
"""

from __future__ import annotations

import json
import math
from typing import Any


def finite_or_null(v: Any) -> Any:
    """`v` with every non-finite float (at any depth of dicts, lists, tuples) as None."""
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: finite_or_null(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [finite_or_null(x) for x in v]
    return v


def dumps(doc: Any, **kwargs: Any) -> str:
    return json.dumps(finite_or_null(doc), allow_nan=False, **kwargs)


def loads(text: str) -> Any:
    """Parse as strict JSON: `Infinity`, `-Infinity` and `NaN` are refused (ValueError)."""
    def refuse(name: str) -> Any:
        raise ValueError(f"not JSON: {name}")
    return json.loads(text, parse_constant=refuse)
