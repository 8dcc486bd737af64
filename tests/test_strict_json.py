"""`--json` outputs are strict JSON: an undefined figure is null, never Infinity/NaN."""

from __future__ import annotations

import json
import math

import pytest

from sewt import strict_json

_strict = strict_json.loads


def test_non_finite_figures_become_null_at_any_depth() -> None:
    doc = {"a": math.inf, "b": [1.0, -math.inf, {"c": math.nan}], "d": (2.5, "x"), "e": 3}
    assert _strict(strict_json.dumps(doc)) == {"a": None, "b": [1.0, None, {"c": None}],
                                               "d": [2.5, "x"], "e": 3}
    with pytest.raises(ValueError, match="Infinity"):
        _strict(json.dumps(doc))  # what the verbs printed before

