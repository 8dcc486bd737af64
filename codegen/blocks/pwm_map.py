"""PWM map (paper §6): flap angle → servo pulse width in whole nanoseconds.

    pulse = clamp(round(neutral + direction · gain · δ), min, max)

Rounded half up with floor(x + 0.5), so the value written to the PWM duty cycle is the
same integer on the target and in the Python model. The clamp keeps every pulse inside the
servo's range even if the angle were not already limited.
"""

import casadi as ca

from sewt.codegen.block import Block, Param, Signal, Symbols, clamp, make_function
from sewt.codegen.config import Config

INPUTS = [Signal(f"flap{i}_cmd_rad", "rad", f"flap {i} command") for i in range(1, 5)]
OUTPUTS = [Signal(f"flap{i}_pulse_ns", "ns", f"flap {i} pulse width") for i in range(1, 5)]


def params_of(cfg: Config) -> list[Param]:
    w = cfg.pwm
    period = 1e9 / w.frequency_hz
    params: list[Param] = []
    for i in range(4):
        n = i + 1
        params += [
            Param(f"flap{n}_neutral_ns", "ns", w.neutral_ns[i], 0.0, period,
                  key=f"pwm.neutral_ns.{i}"),
            Param(f"flap{n}_gain_ns_per_rad", "ns/rad", w.direction[i] * w.gain_ns_per_rad[i],
                  -1e8, 1e8, key=f"pwm.gain_ns_per_rad.{i}", per_key=w.direction[i]),
            Param(f"flap{n}_min_ns", "ns", w.min_ns[i], 0.0, period, key=f"pwm.min_ns.{i}"),
            Param(f"flap{n}_max_ns", "ns", w.max_ns[i], 0.0, period, key=f"pwm.max_ns.{i}"),
        ]
    return params


def build(cfg: Config) -> Block:
    params = params_of(cfg)
    x, u, p = Symbols([], "x"), Symbols(INPUTS, "u"), Symbols(params, "p")
    y = []
    for n in range(1, 5):
        raw = p[f"flap{n}_neutral_ns"] + p[f"flap{n}_gain_ns_per_rad"] * u[f"flap{n}_cmd_rad"]
        y.append(clamp(ca.floor(raw + 0.5), p[f"flap{n}_min_ns"], p[f"flap{n}_max_ns"]))
    f = make_function("pwm_map", x, u, p, [], y)
    return Block("pwm_map", __doc__ or "", INPUTS, OUTPUTS, [], params, f, "§6")
