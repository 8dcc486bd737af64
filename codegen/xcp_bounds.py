"""The C bounds tables the XCP slave enforces on DOWNLOAD, rendered from the manifest.

`sewt_xcp_bounds.{h,c}`: [lo, hi] of every model parameter (the A2L writes the same
numbers as its CHARACTERISTIC limits). `sewt_host_cmd_bounds.{h,c}`: [lo, hi] of every
operator command (host_cmd_t), from codegen/host_commands.py, the same definition the
A2L's `cmd_*` limits come from.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from sewt import __version__, atomic
from sewt.errors import UserError


def model_block(manifest: Mapping[str, Any]) -> dict[str, Any]:
    try:
        return dict(manifest["blocks"]["model"])
    except KeyError as exc:
        raise UserError("manifest: no 'blocks.model' entry (run 'sewt generate')") from exc


def _render(manifest: Mapping[str, Any], out_dir: Path, stem: str, rows_key: str,
            rows: list[dict[str, str]]) -> list[Path]:
    from sewt.codegen.generate import template_environment

    env = template_environment()
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for ext in ("h", "c"):
        template = f"{stem}.{ext}.j2"
        text = env.get_template(template).render(
            template=template,
            version=__version__,
            definition_sha256=manifest.get("definition_sha256", ""),
            **{rows_key: rows},
        )
        written.append(atomic.write_text(out_dir / f"sewt_{stem}.{ext}", text))
    return written


def render_xcp_bounds(manifest: Mapping[str, Any], out_dir: Path) -> list[Path]:
    """Write sewt_xcp_bounds.{h,c}: the slave's [lo, hi] per parameter, from the manifest."""
    from sewt.codegen.generate import c_double

    params = [
        {"name": p["name"], "lo_c": c_double(float(p["lo"])), "hi_c": c_double(float(p["hi"])),
         "switch": bool(p.get("switch", False))}  # a boolean parameter: exactly lo or hi
        for p in model_block(manifest)["params"]
    ]
    return _render(manifest, out_dir, "xcp_bounds", "params", params)


def render_host_cmd_bounds(manifest: Mapping[str, Any], out_dir: Path) -> list[Path]:
    """Write sewt_host_cmd_bounds.{h,c}: [lo, hi] per member of host_cmd_t."""
    from sewt.codegen.generate import c_double
    from sewt.codegen.host_commands import host_commands_of

    commands = [{"member": c.member, "lo_c": c_double(c.lo), "hi_c": c_double(c.hi),
                 "unit": c.unit or "1", "doc": c.doc, "switch": c.switch}
                for c in host_commands_of(manifest)]
    return _render(manifest, out_dir, "host_cmd_bounds", "commands", commands)
