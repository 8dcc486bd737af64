"""All interface definitions of one configuration: the DAQ CAN bus and the PWM channels."""

from __future__ import annotations

from dataclasses import dataclass

from sewt.codegen.config import Config
from sewt.codegen.interfaces.can_daq import CanDaq, build_can_daq
from sewt.codegen.interfaces.pwm import PwmChannel, build_pwm_channels


@dataclass(frozen=True)
class InterfaceDefs:
    can: CanDaq
    pwm: list[PwmChannel]

    @property
    def warnings(self) -> list[str]:
        return list(self.can.warnings)


def build_interfaces(cfg: Config) -> InterfaceDefs:
    """Build and validate; UserError on the first fault, warnings kept on the result."""
    return InterfaceDefs(build_can_daq(cfg), build_pwm_channels(cfg))


def interfaces_sha256(cfg: Config) -> str:
    """Hash of everything the interface C is generated from (the CAN layout file's content
    included, which the config only names), for staleness checks of a generated tree."""
    import dataclasses
    import hashlib
    import json

    defs = build_interfaces(cfg)
    data = {"can": dataclasses.asdict(defs.can), "pwm": [dataclasses.asdict(c) for c in defs.pwm],
            "ts_s": cfg.timing.ts_s}
    data["can"].pop("source", None)
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()
