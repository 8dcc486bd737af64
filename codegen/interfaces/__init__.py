"""Target interfaces defined in Python: DAQ CAN messages and PWM servo channels.

Numbers come from the `[daq]` and `[pwm]` config sections that the `daq_map` and
`pwm_map` blocks use; the frame layout from `[daq] can_layout`. `render_interfaces`
generates the C decoders and tables next to the generated model.
"""

from sewt.codegen.interfaces.can_daq import CanDaq, CanMessage, CanSignal, bus_load
from sewt.codegen.interfaces.defs import InterfaceDefs, build_interfaces, interfaces_sha256
from sewt.codegen.interfaces.pwm import PwmChannel
from sewt.codegen.interfaces.render import render_interfaces

__all__ = [
    "CanDaq",
    "CanMessage",
    "CanSignal",
    "InterfaceDefs",
    "PwmChannel",
    "build_interfaces",
    "bus_load",
    "interfaces_sha256",
    "render_interfaces",
]
