"""Compile `sewt-vwt`: the virtual wind tunnel in C (target_c/vwt/) around the generated wing.

The wing step is the generated block (`sewt_wing.c`, `sewt_wing_casadi.c`, proven bit-exact
against its CasADi definition by `sewt verify`), compiled with the same pinned flags as the
library and the target. The DAQ frame encoder is rendered at build time from the CAN layout
(templates/vwt_daq.*.j2, beside the objects: gen/ stays as generated); the cannelloni
encoder, the sockets and the clock are the target's own files. The build record
(sewt-vwt.json) holds the exact command lines and `cc --version`: anything else is stale.
"""

from __future__ import annotations

import json
from pathlib import Path

from sewt import atomic
from sewt.codegen import toolchain
from sewt.codegen.build_target import POSIX_DEFINES
from sewt.codegen.toolchain import CASADI_EXTRA, PINNED_CFLAGS
from sewt.errors import UserError
from sewt.paths import TARGET_C

EXECUTABLE = "sewt-vwt"
INFO = "sewt-vwt.json"
GENERATED_STEMS = ["sewt_wing", "sewt_wing_casadi"]
RUNTIME = ["cannelloni.c", "net_util.c", "rt_clock.c", "rt_loop.c"]
RENDERED = [("vwt_daq.h.j2", "sewt_vwt_daq.h"), ("vwt_daq.c.j2", "sewt_vwt_daq.c")]


def render_daq(gen_dir: Path, out_dir: Path) -> Path:
    """The DAQ encoder for the configuration the generated tree was made from."""
    from sewt.codegen.config import Config
    from sewt.codegen.generate import template_environment
    from sewt.codegen.interfaces import build_interfaces
    from sewt.codegen.interfaces.render import can_context

    manifest = json.loads((gen_dir / "manifest.json").read_text())
    cfg = Config.model_validate(manifest["config"])
    ts = cfg.timing.ts_s
    ctx = {**can_context(build_interfaces(cfg).can, ts), "ts_s": ts, "per_step": round(ts * 3000)}
    env = template_environment()
    vwt_dir = out_dir / "vwt_gen"
    vwt_dir.mkdir(parents=True, exist_ok=True)
    for template, target in RENDERED:
        text = env.get_template(template).render(template=template, **ctx)
        atomic.write_text(vwt_dir / target, text)
    return vwt_dir


def vwt_sources(gen_dir: Path, vwt_dir: Path) -> list[Path]:
    missing = [s for s in GENERATED_STEMS if not (gen_dir / f"{s}.c").is_file()]
    if missing:
        raise UserError(f"{gen_dir}: generated {', '.join(missing)}.c missing "
                        "(run 'sewt generate' first)")
    return [*sorted((TARGET_C / "vwt").glob("*.c")), *[TARGET_C / n for n in RUNTIME],
            *[gen_dir / f"{s}.c" for s in GENERATED_STEMS], vwt_dir / "sewt_vwt_daq.c"]


def vwt_plan(gen_dir: Path, out_dir: Path, cc: str, vwt_dir: Path) -> toolchain.Plan:
    incs = [f"-I{gen_dir}", f"-I{TARGET_C}", f"-I{TARGET_C / 'vwt'}", f"-I{vwt_dir}"]
    return toolchain.plan(
        cc, vwt_sources(gen_dir, vwt_dir), out_dir / "vwt_obj", out_dir / EXECUTABLE,
        lambda s: [*PINNED_CFLAGS, *POSIX_DEFINES, *incs,
                   *(CASADI_EXTRA if s.stem.endswith("_casadi") else [])],
    )


def _record(out_dir: Path) -> dict[str, object]:
    try:
        return dict(json.loads((out_dir / INFO).read_text()))
    except (OSError, ValueError):
        return {}


def build_vwt(gen_dir: Path, out_dir: Path, cc: str) -> Path:
    """Compile and link `out_dir/sewt-vwt`; skipped when the record says exactly this build
    was done."""
    if not (gen_dir / "manifest.json").is_file():
        raise UserError(f"{gen_dir}: no generated code (run 'sewt generate' first)")
    vwt_dir = render_daq(gen_dir, out_dir)
    p = vwt_plan(gen_dir, out_dir, cc, vwt_dir)
    if toolchain.is_current(_record(out_dir), p):
        return p.output
    record = toolchain.build_record(p)
    exe = toolchain.execute(p)
    atomic.write_json(out_dir / INFO, {
        "executable": EXECUTABLE, **record, "cflags": [*PINNED_CFLAGS, *POSIX_DEFINES],
        "casadi_cflags": CASADI_EXTRA,
    })
    return exe
