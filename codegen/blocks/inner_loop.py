"""Inner-loop integrated controller (paper §5.2): K = [K_r K_y] from a design file.

    x_k+1 = A x_k + B u_k,   δ_raw = C x_k + D u_k,   u = c · [M_x,cmd, M_x, g · acc1..4]

The command is then rate-limited against the previous output and saturated at ±flap_limit,
in that order, so the output never leaves the limit and never moves faster than the slew.
The target runtime applies the same limits once more, last, in hand-written C.

Engagement (docs/control_law.md), independent of the design's matrices:
- while ctrl_enable is 0 the controller state is held at zero and the target is neutral,
  so the flaps slew back to zero and a later engagement starts from x = 0, δ = 0;
- after engagement every controller input is scaled by c = smoothstep(f_c), f_c rising from
  0 to 1 over `engage_fade_s`: the first engaged output is C·0 + D·(0·u) = 0, continuous
  with neutral, and the controller's state evolves with the inputs it is actually given
  (the inputs are faded, not the output, so nothing inside the controller winds up);
- the GLA accelerations (the design's `gla_inputs`) are scaled by g = smoothstep(f_g), f_g
  moving towards gla_enable (0/1) by Ts/`gla_fade_s` per step up, Ts/`gla_fade_out_s`
  down, and reset to 0 while not engaged: switching GLA on (or engaging with it on) fades
  it in, switching it off fades it out. smoothstep(f) = 3f² − 2f³, polynomial, bit-exact
  with any libm.
"""

import casadi as ca

from sewt.codegen import state_space
from sewt.codegen.block import Block, Param, Signal, Symbols, clamp, make_function
from sewt.codegen.blocks.fade import fade_next, smoothstep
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
FADE_STATES = [
    Signal("ctrl_fade", "1", "controller input fade-in since engagement, 0..1"),
    Signal("gla_fade", "1", "GLA feedback fade, 0..1"),
]


def params_of(cfg: Config) -> list[Param]:
    c = cfg.inner_loop
    return [
        Param("flap_limit_rad", "rad", c.flap_limit_deg * DEG, 0.0, 30 * DEG,
              key="inner_loop.flap_limit_deg", per_key=DEG),
        Param("flap_rate_limit_rad_s", "rad/s", c.flap_rate_limit_deg_s * DEG, 0.0, 5000 * DEG,
              key="inner_loop.flap_rate_limit_deg_s", per_key=DEG),
        Param("engage_fade_s", "s", cfg.engagement.fade_s, 0.001, 10.0, key="engagement.fade_s"),
        Param("gla_fade_s", "s", cfg.engagement.gla_fade_s, 0.001, 10.0,
              key="engagement.gla_fade_s"),
        Param("gla_fade_out_s", "s", cfg.engagement.gla_fade_out_s, 0.001, 10.0,
              key="engagement.gla_fade_out_s"),
    ]


def build(cfg: Config, design: Design | None = None) -> Block:
    c, ts = cfg.inner_loop, cfg.timing.ts_s
    design = design or load_design(c.design_file, ts)
    n = design.order
    states = [Signal(f"k{i}", "1", "controller state") for i in range(n)]
    states += [Signal(f"flap{i}_prev_rad", "rad", "previous flap command") for i in range(1, 5)]
    states += FADE_STATES
    params = params_of(cfg)
    x, u, p = Symbols(states, "x"), Symbols(INPUTS, "u"), Symbols(params, "p")
    enabled = u["ctrl_enable"] > 0.5
    gla_step = ca.if_else(u["gla_enable"] > 0.5, ts / p["gla_fade_s"],
                          -ts / p["gla_fade_out_s"])
    ctrl_fade_next = fade_next(x["ctrl_fade"], enabled, ts / p["engage_fade_s"])
    gla_fade_next = ca.if_else(enabled, clamp(x["gla_fade"] + gla_step, 0.0, 1.0), 0.0)
    fade, gla = smoothstep(x["ctrl_fade"]), smoothstep(x["gla_fade"])
    gated = {f"acc{i}_m_s2": f"acc{i}_m_s2" in design.gla_inputs for i in range(1, 5)}
    ctrl_in = [u["mx_cmd_wt_nm"], u["mx_wt_nm"]] + [
        gla * u[name] if gate else u[name] for name, gate in gated.items()
    ]
    uc = fade * ca.vertcat(*ctrl_in)
    xc = ca.vertcat(*[x[f"k{i}"] for i in range(n)]) if n else ca.SX(0, 1)
    if n:  # loops over constant arrays above a size threshold (codegen/state_space.py)
        x_next, raw = state_space.products("inner_loop", design.a, design.b, design.c,
                                           design.d, xc, uc)
    else:
        x_next, raw = xc, ca.mtimes(ca.DM(design.d), uc)

    step = p["flap_rate_limit_rad_s"] * ts
    lim = p["flap_limit_rad"]
    flaps = []
    for i in range(4):
        prev = x[f"flap{i + 1}_prev_rad"]
        target = ca.if_else(enabled, raw[i], 0.0)
        flaps.append(clamp(prev + clamp(target - prev, -step, step), -lim, lim))
    k_next = [ca.if_else(enabled, x_next[i], 0.0) for i in range(n)]
    x_all = [*k_next, *flaps, ctrl_fade_next, gla_fade_next]
    f = make_function("inner_loop", x, u, p, x_all, flaps)
    doc = (__doc__ or "") + f"\nDesign: {design.name} (order {n}, sha256 {design.sha256[:12]})."
    return Block("inner_loop", doc, INPUTS, OUTPUTS, states, params, f, "§5.2 Fig. 10")
