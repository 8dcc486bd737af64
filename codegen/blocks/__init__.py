"""The blocks of the chain, one module each (paper §4–6).

`config_params` collects every block's parameters for a configuration without building
any CasADi function: the configuration's validation takes the bounds from here (one
source of truth for each bound; codegen/config.py).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from sewt.codegen.block import Param
    from sewt.codegen.config import Config


def config_params(cfg: Config) -> list[tuple[str, Param]]:
    """(block name, parameter) for every parameter of every block; raises
    sewt.codegen.block.ParamRangeError at the first value outside its block's bounds."""
    from sewt.codegen.block import ParamRangeError
    from sewt.codegen.blocks import (
        control_interface,
        daq_map,
        error_controller,
        inner_loop,
        pilot_command,
        pwm_map,
        reference_model,
        roll_sim,
        sim_interface,
    )

    out: list[tuple[str, Param]] = []
    for name, params in (
        ("daq_map", lambda: daq_map.params_of(cfg)),
        ("sim_interface", lambda: sim_interface.params_of(cfg)),
        ("roll_sim", lambda: roll_sim.params_of(cfg)),
        ("pilot_command", lambda: pilot_command.params_of(cfg)),
        ("reference_model", lambda: reference_model.params_of(cfg)),
        ("error_controller", lambda: error_controller.params_of(cfg, None)),
        ("control_interface", lambda: control_interface.params_of(cfg)),
        ("inner_loop", lambda: inner_loop.params_of(cfg)),
        ("pwm_map", lambda: pwm_map.params_of(cfg)),
    ):
        try:
            out += [(name, p) for p in params()]
        except ParamRangeError as exc:
            exc.block = name
            raise
    return out
