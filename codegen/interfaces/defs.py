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
