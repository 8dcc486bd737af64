"""A configuration whose DAQ messages time out after 500 ms instead of 5: the tests that feed
a free-running target from a Python thread (which this VM stalls for milliseconds) use it, so
that only the faults they inject are faults."""

from __future__ import annotations

import json
from pathlib import Path

from sewt.codegen.config import Config
from sewt.codegen.interfaces.can_daq import default_layout, layout_to_dict

TIMEOUT_MS = 500.0


def slow_daq_config(directory: Path) -> Config:
    layout = layout_to_dict(default_layout())
    for m in layout["messages"]:
        m["timeout_ms"] = TIMEOUT_MS
    (directory / "layout.json").write_text(json.dumps(layout))
    return Config.model_validate({"daq": {"can_layout": str(directory / "layout.json")}})
