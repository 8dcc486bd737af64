"""The chained 1 kHz step: every block wired as on the target (paper Fig. 6 / Fig. 7).

    raw DAQ ─► daq_map ─► M_x,WT, acc ─┬────────────────────────────► inner_loop ─► flaps
                                        └─► sim_interface ─► roll_sim ─┐     ▲
    stick ─► pilot_command ─► reference_model ─► error_controller ◄──Φ,p┘     │
                                                   └─► control_interface ─M_x,cmd

The roll simulation's outputs are its state at the start of the step, so the whole step
is one explicit pass. The PWM map stays a block of its own: the target applies its last
safety limits between the model and the pulse widths.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from sewt.codegen.block import Block, Param, Signal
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
    wing,
)
from sewt.codegen.config import BlockBoundError, Config, check_blocks
from sewt.codegen.design_file import Design, load_design

CHAIN_ORDER = [
    "daq_map",
    "sim_interface",
    "roll_sim",
    "pilot_command",
    "reference_model",
    "error_controller",
    "control_interface",
    "inner_loop",
]

MODEL_INPUTS = [
    Signal("stick_roll_rate_rad_s", "rad/s", "pilot stick roll-rate command"),
    Signal("ctrl_enable", "1", "controller enable (0/1)"),
    Signal("gla_enable", "1", "GLA feedback path enable (0/1)"),
    *daq_map.INPUTS,
]
_MONITOR = [
    ("pilot_command", "phi_cmd_rad"),
    ("pilot_command", "phi_dot_cmd_rad_s"),
    ("pilot_command", "attitude_weight"),
    ("reference_model", "phi_ref_rad"),
    ("reference_model", "phi_dot_ref_rad_s"),
    ("reference_model", "phi_ddot_ref_rad_s2"),
    ("error_controller", "pdot_cmd_ac_rad_s2"),
    ("control_interface", "mx_cmd_wt_nm"),
    ("daq_map", "mx_wt_nm"),
    ("sim_interface", "mx_ac_nm"),
    ("daq_map", "acc1_m_s2"),
    ("daq_map", "acc2_m_s2"),
    ("daq_map", "acc3_m_s2"),
    ("daq_map", "acc4_m_s2"),
    ("roll_sim", "phi_rad"),
    ("roll_sim", "p_rad_s"),
    ("roll_sim", "pdot_rad_s2"),
    ("error_controller", "correction_rad_s2"),
]


@dataclass
class Definitions:
    """Every block of a configuration, the chained model, and the design it was built with."""

    config: Config
    design: Design
    blocks: dict[str, Block]
    model: Block

    def all_blocks(self) -> list[Block]:
        """The model first, then each block alone (the order of generation and verification)."""
        return [self.model, *self.blocks.values()]


def build_definitions(cfg: Config) -> Definitions:
    """Every block and the chained model of `cfg`. A value outside its block's bounds is the
    one-line user error (key, value, whole range; the config file's name when `cfg` came
    from one), whoever built `cfg` (load_config checks it already; Config.model_validate
    does not), not a ParamRangeError from the block's constructor."""
    try:
        check_blocks(cfg)
    except BlockBoundError as exc:
        if cfg.source == "<defaults>":  # not from a file (Config.model_validate)
            raise
        raise BlockBoundError(f"{cfg.source}: {exc}", exc.loc) from None
    design = load_design(cfg.inner_loop.design_file, cfg.timing.ts_s)
    blocks = {
        "daq_map": daq_map.build(cfg),
        "sim_interface": sim_interface.build(cfg),
        "roll_sim": roll_sim.build(cfg),
        "pilot_command": pilot_command.build(cfg),
        "reference_model": reference_model.build(cfg),
        "error_controller": error_controller.build(cfg, design),
        "control_interface": control_interface.build(cfg),
        "inner_loop": inner_loop.build(cfg, design),
        "pwm_map": pwm_map.build(cfg),
        # the tunnel's stand-in wing: not on the target, but the SIL's and the C vwt's
        "wing": wing.build(cfg),
    }
    return Definitions(cfg, design, blocks, _chain(blocks))


def _chain(blocks: dict[str, Block]) -> Block:
    params = _merged_params([blocks[name] for name in CHAIN_ORDER])
    states = [
        Signal(f"{name}_{s.name}", s.unit, s.doc, s.initial)
        for name in CHAIN_ORDER
        for s in blocks[name].states
    ]
    p = ca.SX.sym("p", len(params))
    x = ca.SX.sym("x", len(states))
    u = ca.SX.sym("u", len(MODEL_INPUTS))
    pvals = {prm.name: p[i] for i, prm in enumerate(params)}
    sig = {s.name: u[i] for i, s in enumerate(MODEL_INPUTS)}
    sig["mz_ac_nm"] = ca.SX(0.0)  # yaw moment: negligible in the paper's test (§4.1)
    produced: dict[tuple[str, str], ca.SX] = {}
    x_next: list[ca.SX] = []
    offset = 0
    for name in CHAIN_ORDER:
        blk = blocks[name]
        xs = x[offset : offset + len(blk.states)]
        offset += len(blk.states)
        ins = ca.vertcat(*[_wire(name, s.name, sig) for s in blk.inputs])
        ps = ca.vertcat(*[pvals[prm.name] for prm in blk.params])
        xn, y = blk.function(xs, ins, ps)
        x_next.append(xn)
        for i, s in enumerate(blk.outputs):
            produced[(name, s.name)] = y[i]
            sig.setdefault(s.name, y[i])
    outputs = [*blocks["inner_loop"].outputs] + [
        _signal_of(blocks[b], n) for b, n in _MONITOR
    ]
    ys = [produced[("inner_loop", s.name)] for s in blocks["inner_loop"].outputs]
    ys += [produced[key] for key in _MONITOR]
    f = ca.Function(
        "sewt_model_f", [x, u, p], [ca.vertcat(*x_next), ca.vertcat(*ys)],
        ["x", "u", "p"], ["x_next", "y"],
    )
    doc = __doc__ or ""
    return Block("model", doc, MODEL_INPUTS, outputs, states, params, f, "Figs. 6-7")


def _wire(block: str, name: str, sig: dict[str, ca.SX]) -> ca.SX:
    if name not in sig:
        raise KeyError(f"chain: input {name!r} of block {block!r} is produced by no earlier block")
    return sig[name]


def _signal_of(block: Block, name: str) -> Signal:
    return next(s for s in block.outputs if s.name == name)


def _merged_params(blocks: list[Block]) -> list[Param]:
    """One runtime parameter per name: ω0 and ζ shared by pilot and reference model stay one."""
    merged: dict[str, Param] = {}
    for blk in blocks:
        for prm in blk.params:
            seen = merged.setdefault(prm.name, prm)
            if seen != prm:
                raise ValueError(f"parameter {prm.name} defined differently by two blocks")
    return list(merged.values())
