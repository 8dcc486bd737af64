"""Render the interface C (CAN decoders, PWM table, target facts) from Jinja2 templates.

Same environment rules as the block glue: StrictUndefined, trim/lstrip blocks, trailing
newline kept, every file headed with its template, no timestamps. The output depends only
on the configuration and the definitions.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sewt.codegen.chain import Definitions
from sewt.codegen.config import DEG, Config
from sewt.codegen.generate import template_environment
from sewt.codegen.host_commands import stick_limit_rad_s
from sewt.codegen.interfaces.can_daq import CanDaq, bus_load, timeout_steps
from sewt.codegen.interfaces.defs import InterfaceDefs, build_interfaces

OUTPUTS = [
    ("can_daq.h.j2", "sewt_can_daq.h"),
    ("can_daq.c.j2", "sewt_can_daq.c"),
    ("pwm_channels.h.j2", "sewt_pwm_channels.h"),
    ("pwm_channels.c.j2", "sewt_pwm_channels.c"),
    ("target_config.h.j2", "sewt_target_config.h"),
    ("target_params.h.j2", "sewt_target_params.h"),
    ("target_params.c.j2", "sewt_target_params.c"),
]


def can_context(daq: CanDaq, ts_s: float) -> dict[str, Any]:
    messages = []
    for m in daq.messages:
        sigs = []
        for s in m.signals:
            sigs.append({
                "name": s.name, "channel": s.channel, "start_bit": s.start_bit,
                "length": s.length, "byte_order": s.byte_order, "signed": s.signed,
                # the range the target checks: raw range narrowed to the plausible values
                "scale": s.scale, "offset": s.offset, "unit": s.unit,
                "raw_min": s.check_raw_range()[0], "raw_max": s.check_raw_range()[1],
                "model_input": s.model_input,
                "shift": s.shift_in_u64(), "mask": (1 << s.length) - 1,
                "sign_bit": 1 << (s.length - 1),
            })
        messages.append({
            "name": m.name, "c_name": m.c_name, "prefix": f"sewt_can_{m.c_name}",
            "macro": f"SEWT_CAN_{m.c_name.upper()}", "frame_id": m.frame_id, "dlc": m.dlc,
            "extended": m.extended, "rate_hz": m.rate_hz, "timeout_ms": m.timeout_ms,
            "timeout_steps": timeout_steps(m, ts_s), "signals": sigs,
            "any_le": any(s.byte_order == "little_endian" for s in m.signals),
            "any_be": any(s.byte_order == "big_endian" for s in m.signals),
        })
    return {
        "messages": messages,
        "signals": [s for m in messages for s in m["signals"]],
        "bitrate": daq.bitrate,
        "load": bus_load(daq),
        "source": daq.source if daq.source == "default" else Path(daq.source).name,
    }


def render_can(daq: CanDaq, ts_s: float, out_dir: Path) -> list[Path]:
    """Only the CAN decoder pair (used by the decoder tests with arbitrary layouts)."""
    env = template_environment()
    ctx = can_context(daq, ts_s)
    paths = []
    for template, target in OUTPUTS[:2]:
        text = env.get_template(template).render(template=template, **ctx)
        (out_dir / target).write_text(text, encoding="utf-8")
        paths.append(out_dir / target)
    return paths


def render_interfaces(
    defs: Definitions | InterfaceDefs, cfg: Config, out_dir: Path
) -> list[Path]:
    """Write the interface C into `out_dir` beside the generated model; return the paths."""
    from sewt.codegen.generate import definition_sha256, params_sha256

    idefs = defs if isinstance(defs, InterfaceDefs) else build_interfaces(cfg)
    if isinstance(defs, InterfaceDefs):
        from sewt.codegen.chain import build_definitions

        chain = build_definitions(cfg)
    else:
        chain = defs
    ts_s = cfg.timing.ts_s
    ctx: dict[str, Any] = {
        **can_context(idefs.can, ts_s),
        "channels": idefs.pwm,
        "ts_s": ts_s,
        "ts_ns": round(ts_s * 1e9),
        "stick_max_rad_s": 2.0 * stick_limit_rad_s(cfg.pilot),
        "flap_limit_rad": cfg.inner_loop.flap_limit_deg * DEG,
        "flap_rate_limit_rad_s": cfg.inner_loop.flap_rate_limit_deg_s * DEG,
        "n_params": len(chain.model.params),
        "params": chain.model.params,
        "params_sha256": params_sha256(chain.model),
        "definition_sha256": definition_sha256(chain),
    }
    env = template_environment()
    paths = []
    for template, target in OUTPUTS:
        text = env.get_template(template).render(template=template, **ctx)
        (out_dir / target).write_text(text, encoding="utf-8")
        paths.append(out_dir / target)
    return paths
