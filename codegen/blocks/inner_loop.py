"""Inner-loop integrated controller (paper §5.2): K = [K_r K_y] from a design file.

    x_k+1 = A x_k + B u_k,   δ_raw = C x_k + D u_k,   u = [M_x,cmd, M_x, g · acc1..4]

g is the GLA switch (0/1) on the acceleration feedback. With the controller disabled its
state is held at zero (a clean start when it is switched on) and the target is neutral.
The command is then rate-limited against the previous output and saturated at ±flap_limit,
in that order, so the output never leaves the limit and never moves faster than the slew.
The target runtime applies the same limits once more, last, in hand-written C.
"""

import casadi as ca

from sewt.codegen.block import Block, Param, Signal, Symbols, clamp, make_function
from sewt.codegen.config import DEG, Config
from sewt.codegen.design_file import Design, load_design

INPUTS = [
    Signal("mx_cmd_wt_nm", "N*m", "commanded roll moment, tunnel scale"),
    Signal("mx_wt_nm", "N*m", "measured balance roll moment"),
    *[Signal(f"acc{i}_m_s2", "m/s^2", f"wing-tip acceleration {i}") for i in range(1, 5)],
    Signal("ctrl_enable", "1", "controller enable (0/1)"),
    Signal("gla_enable", "1", "GLA feedback path enable (0/1)"),
]
OUTPUTS = [Signal(f"flap{i}_cmd_rad", "rad", f"flap {i} command, limited") for i in range(1, 5)]


def build(cfg: Config, design: Design | None = None) -> Block:
    c, ts = cfg.inner_loop, cfg.timing.ts_s
    design = design or load_design(c.design_file, ts)
    n = design.order
    states = [Signal(f"k{i}", "1", "controller state") for i in range(n)]
    states += [Signal(f"flap{i}_prev_rad", "rad", "previous flap command") for i in range(1, 5)]
    params = [
        Param("flap_limit_rad", "rad", c.flap_limit_deg * DEG, 0.0, 30 * DEG),
        Param("flap_rate_limit_rad_s", "rad/s", c.flap_rate_limit_deg_s * DEG, 0.0, 5000 * DEG),
    ]
    x, u, p = Symbols(states, "x"), Symbols(INPUTS, "u"), Symbols(params, "p")
    enabled = u["ctrl_enable"] > 0.5
    gla = ca.if_else(u["gla_enable"] > 0.5, 1.0, 0.0)
    gated = {f"acc{i}_m_s2": f"acc{i}_m_s2" in design.gla_inputs for i in range(1, 5)}
    ctrl_in = [u["mx_cmd_wt_nm"], u["mx_wt_nm"]] + [
        gla * u[name] if gate else u[name] for name, gate in gated.items()
    ]
    uc = ca.vertcat(*ctrl_in)
    xc = ca.vertcat(*[x[f"k{i}"] for i in range(n)]) if n else ca.SX(0, 1)
    x_next = ca.mtimes(ca.DM(design.a), xc) + ca.mtimes(ca.DM(design.b), uc) if n else xc
    raw = (ca.mtimes(ca.DM(design.c), xc) if n else 0) + ca.mtimes(ca.DM(design.d), uc)

    step = p["flap_rate_limit_rad_s"] * ts
    lim = p["flap_limit_rad"]
    flaps = []
    for i in range(4):
        prev = x[f"flap{i + 1}_prev_rad"]
        target = ca.if_else(enabled, raw[i], 0.0)
        flaps.append(clamp(prev + clamp(target - prev, -step, step), -lim, lim))
    k_next = [ca.if_else(enabled, x_next[i], 0.0) for i in range(n)]
    f = make_function("inner_loop", x, u, p, [*k_next, *flaps], flaps)
    doc = (__doc__ or "") + f"\nDesign: {design.name} (order {n}, sha256 {design.sha256[:12]})."
    return Block("inner_loop", doc, INPUTS, OUTPUTS, states, params, f, "§5.2 Fig. 10")
