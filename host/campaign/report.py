"""DIR/report.html (self-contained: the PNGs inlined) and the PNGs beside it: the
acceptance map over two swept parameters, each recorded metric against each swept
parameter, and the worst cases with the `sewt sil` command that reproduces each one
(its configuration and wing written as TOML files under DIR/cases/<hash>/)."""

from __future__ import annotations

import argparse
import base64
import functools
import html
import json
import math
import shlex
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from sewt import atomic
from sewt.codegen.config import Config
from sewt.host.campaign.scenario import SIL_FLAGS
from sewt.host.campaign.spec import Spec
from sewt.host.wing.params import DEFAULT_FILE, load_params

WORST = 10


def write(spec: Spec, rows: list[dict[str, Any]], out: Path) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    figures = [f for f in (_acceptance_map(spec, rows, out), *_curves(spec, rows, out)) if f]
    worst = _worst(spec, rows)
    commands = [reproduce(spec, r, out) for r in worst]
    path = out / "report.html"
    page = _html(spec, rows, figures, worst, commands).encode("utf-8")
    atomic.write_kept(path, lambda fh: fh.write(page), "campaign report")
    return path


def metric_names(spec: Spec, rows: list[dict[str, Any]]) -> list[str]:
    if spec.metrics:
        return spec.metrics
    names: list[str] = []
    for r in rows:
        names += [k.removeprefix("metric.") for k in r if k.startswith("metric.")
                  and r[k] is not None and k.removeprefix("metric.") not in names]
    return names


def _status(r: dict[str, Any]) -> str:
    return "failed" if r["error"] is not None else "accepted" if r["accepted"] else "rejected"


STYLE = {"accepted": ("tab:green", "o"), "rejected": ("tab:red", "s"),
         "failed": ("black", "x")}


def _acceptance_map(spec: Spec, rows: list[dict[str, Any]], out: Path) -> Path | None:
    if not spec.report_map:
        return None
    kx, ky = spec.report_map
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    for status, (color, marker) in STYLE.items():
        sel = [r for r in rows if _status(r) == status]
        if sel:
            ax.scatter([r[kx] for r in sel], [r[ky] for r in sel], c=color, marker=marker,
                       label=f"{status} ({len(sel)})", s=36)
    ax.set_xlabel(kx)
    ax.set_ylabel(ky)
    ax.set_title(f"acceptance: {kx} × {ky}", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    return _save(fig, out / "acceptance_map.png")


def _curves(spec: Spec, rows: list[dict[str, Any]], out: Path) -> list[Path]:
    paths = []
    ok = [r for r in rows if r["error"] is None]
    for key in spec.swept:
        for metric in metric_names(spec, rows):
            col = f"metric.{metric}"
            pts = sorted((r[key], r[col]) for r in ok if r.get(col) is not None)
            if not pts:
                continue
            fig, ax = plt.subplots(figsize=(6.4, 4.0))
            xs, ys = zip(*pts, strict=True)
            style = "o-" if len(spec.vary) == 1 else "o"
            ax.plot(xs, ys, style, ms=4)
            for bound in (spec.accept or {}).get(metric, {}).values():
                ax.axhline(bound, color="tab:red", ls="--", lw=1)
            ax.set_xlabel(key)
            ax.set_ylabel(metric)
            ax.grid(True, alpha=0.3)
            safe = f"{metric}_vs_{key}".replace("/", "_")
            paths.append(_save(fig, out / f"{safe}.png"))
    return paths


def _save(fig: plt.Figure, path: Path) -> Path:
    """Whole or not at all (kept elsewhere, and said where, if `path` cannot be written)."""
    try:
        fig.tight_layout()
        atomic.write_kept(path, lambda fh: fig.savefig(fh, format="png", dpi=90), "figure")
    finally:
        plt.close(fig)
    return path


def margin(spec: Spec, r: dict[str, Any]) -> float:
    """How far inside the [accept] bounds a case is (relative; negative: outside)."""
    if r["error"] is not None:
        return -math.inf
    if not spec.accept:
        return 1.0 if r["accepted"] else -1.0
    worst = math.inf
    for key, rule in spec.accept.items():
        v = r.get(f"metric.{key}")
        if v is None or not math.isfinite(v):
            return -math.inf
        for side, bound in rule.items():
            d = (v - bound) if side == "min" else (bound - v)
            worst = min(worst, d / max(abs(bound), 1e-12))
    return worst


def _worst(spec: Spec, rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return sorted(rows, key=lambda r: (margin(spec, r), r["case"]))[:WORST]


def reproduce(spec: Spec, r: dict[str, Any], out: Path) -> str:
    """The single `sewt sil` run of this case: its configuration and wing as files (when
    they differ from the defaults), its scenario arguments as flags where `sewt sil` has
    one (the others are named after the command)."""
    task = next(t for t in spec.tasks if t["case_hash"] == r["case_hash"])
    folder = out / "cases" / r["case_hash"][:16]
    cmd = ["sewt", "sil", str(spec.scenario), "--json"]
    if task["config"] != Config().model_dump(mode="json"):
        folder.mkdir(parents=True, exist_ok=True)
        atomic.write_text(folder / "config.toml", to_toml(task["config"]))
        cmd += ["--config", str(folder / "config.toml")]
    if task["wing"] != load_params(DEFAULT_FILE).model_dump(mode="json"):
        folder.mkdir(parents=True, exist_ok=True)
        atomic.write_text(folder / "wing.toml", to_toml(task["wing"]))
        cmd += ["--wing", str(folder / "wing.toml")]
    rest = []
    have = sil_options()
    for arg, value in task["scenario_args"].items():
        flag = SIL_FLAGS.get((spec.scenario, arg))
        if flag in have:
            cmd += [flag, repr(value)]
        else:
            rest.append(f"scenario.{arg} = {value!r}")
    text = shlex.join(cmd)
    return text + (f"   # no sewt sil flag for {', '.join(rest)}" if rest else "")


@functools.cache
def sil_options() -> set[str]:
    """The flags this `sewt sil` takes (a flag another version adds is used once it exists)."""
    from sewt.host.commands import sil

    sub = argparse.ArgumentParser().add_subparsers()
    sil.register(sub)
    return {o for a in sub.choices["sil"]._actions for o in a.option_strings}


def to_toml(doc: dict[str, Any]) -> str:
    """A configuration or wing dump as TOML (tables of scalars and lists, arrays of tables);
    floats by repr, which round-trips every double."""
    lines: list[str] = []

    def value(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, float):
            return "inf" if v == math.inf else "-inf" if v == -math.inf else repr(v)
        if isinstance(v, int):
            return str(v)
        if isinstance(v, str):
            return json.dumps(v)
        return "[" + ", ".join(value(x) for x in v) + "]"

    def table(name: str, d: dict[str, Any]) -> None:
        scalars = {k: v for k, v in d.items() if not isinstance(v, dict)
                   and not (isinstance(v, list) and v and isinstance(v[0], dict))}
        if name and scalars:
            lines.append(f"[{name}]")
        lines.extend(f"{k} = {value(v)}" for k, v in scalars.items())
        if scalars:
            lines.append("")
        for k, v in d.items():
            sub = f"{name}.{k}" if name else k
            if isinstance(v, dict):
                table(sub, v)
            elif isinstance(v, list) and v and isinstance(v[0], dict):
                for item in v:
                    lines.append(f"[[{sub}]]")
                    lines.extend(f"{ik} = {value(iv)}" for ik, iv in item.items())
                    lines.append("")

    table("", doc)
    return "\n".join(lines)


def _img(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode()
    return f'<figure><img src="data:image/png;base64,{data}" alt="{html.escape(path.name)}">' \
           f"<figcaption>{html.escape(path.name)}</figcaption></figure>"


def _html(spec: Spec, rows: list[dict[str, Any]], figures: list[Path],
          worst: list[dict[str, Any]], commands: list[str]) -> str:
    counts = {s: sum(_status(r) == s for r in rows) for s in STYLE}
    shown = metric_names(spec, rows)[:6]
    head = ["case", *spec.swept, *shown, "status", "error"]
    body = []
    for r, cmd in zip(worst, commands, strict=True):
        cells = [str(r["case"]), *(f"{r[k]:.6g}" for k in spec.swept),
                 *(_fmt(r.get(f"metric.{m}")) for m in shown), _status(r), r["error"] or ""]
        body.append("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in cells) + "</tr>")
        body.append(f'<tr><td colspan="{len(head)}"><code>{html.escape(cmd)}</code></td></tr>')
    accept = ("; ".join(f"{k} {' '.join(f'{s} {b:g}' for s, b in v.items())}"
                        for k, v in spec.accept.items()) if spec.accept
              else f"scenario {spec.scenario}'s own acceptance (sewt sil)")
    return f"""<!doctype html>
<html><head><meta charset="utf-8"><title>sewt campaign: {html.escape(spec.title)}</title>
<style>body{{font-family:sans-serif;max-width:70em;margin:2em auto}}
table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 6px;font-size:90%}}
img{{max-width:100%}}figure{{display:inline-block;margin:0.5em}}</style></head><body>
<h1>Campaign {html.escape(spec.title)}</h1>
<p>Spec <code>{html.escape(str(spec.path))}</code>, scenario {spec.scenario},
{len(rows)} cases: {counts['accepted']} accepted, {counts['rejected']} rejected,
{counts['failed']} failed. Acceptance: {html.escape(accept)}.</p>
<p>Swept: {html.escape(', '.join(spec.swept) or '(nothing)')}.</p>
<h2>Worst cases</h2>
<table><tr>{''.join(f'<th>{html.escape(h)}</th>' for h in head)}</tr>
{''.join(body)}</table>
<h2>Figures</h2>
{''.join(_img(f) for f in figures)}
</body></html>
"""


def _fmt(v: Any) -> str:
    return "" if v is None else f"{v:.6g}"
