"""`sewt generate`: CasADi C for the math, Jinja2 templates for the glue, a manifest for both.

Output depends only on the definitions (configuration, design file, sewt's own sources):
no timestamps, no absolute paths, so the same inputs give a byte-identical tree.
"""

from __future__ import annotations

import hashlib
import json
import os
import secrets
import shutil
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import jinja2

from sewt import __version__
from sewt.codegen.block import Block
from sewt.codegen.chain import Definitions
from sewt.errors import UserError
from sewt.paths import CODEGEN, TEMPLATES

MANIFEST = "manifest.json"
RUNNER_SOURCE = "runner/sewt_verify_runner.c"  # a main(): kept out of the library's *.c
CASADI_OPTIONS = {
    "with_header": True,
    "casadi_int": "int",
    "casadi_real": "double",
    "with_export": False,
    "main": False,
    "mex": False,
    "avoid_stack": True,
    "verbose": False,
}


@dataclass(frozen=True)
class Generated:
    out_dir: Path
    manifest: dict[str, Any]

    @property
    def definition_sha256(self) -> str:
        return str(self.manifest["definition_sha256"])


def c_double(value: float) -> str:
    """A C double literal that reads back to exactly `value` (17 significant digits)."""
    text = f"{value:.17g}"
    return text if any(ch in text for ch in ".eEn") else text + ".0"


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def generator_sha256() -> str:
    """Hash of sewt's own generator sources and templates: a change there regenerates."""
    h = hashlib.sha256(__version__.encode())
    for path in sorted([*CODEGEN.rglob("*.py"), *TEMPLATES.glob("*.j2")]):
        h.update(path.relative_to(CODEGEN.parent).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def definition_sha256(defs: Definitions) -> str:
    """Hash of what the generated tree is made from: every block's CasADi function, signals
    and defaults, and the interface definitions (CAN layout file content included)."""
    from sewt.codegen.interfaces.defs import interfaces_sha256

    h = hashlib.sha256(interfaces_sha256(defs.config).encode())
    for blk in defs.all_blocks():
        h.update(json.dumps(block_manifest(blk), sort_keys=True).encode())
        h.update(blk.function.serialize().encode())
    return h.hexdigest()


def params_sha256(blk: Block) -> str:
    """Hash of the model's parameter set (names and default bit patterns), for arming checks."""
    text = ";".join(f"{p.name}={p.value.hex()}" for p in blk.params)
    return _sha(text.encode())


def block_manifest(blk: Block) -> dict[str, Any]:
    def sig(s: Any) -> dict[str, Any]:
        return {"name": s.name, "unit": s.unit, "doc": s.doc}

    return {
        "c_name": blk.c_name,
        "paper": blk.paper,
        "casadi_function": blk.function.name(),
        "n_ops": int(blk.function.n_instructions()),
        "inputs": [sig(s) for s in blk.inputs],
        "outputs": [sig(s) for s in blk.outputs],
        "states": [{**sig(s), "initial": s.initial} for s in blk.states],
        "params": [
            {**sig(p), "value": p.value, "lo": p.lo, "hi": p.hi} for p in blk.params
        ],
    }


def template_environment() -> jinja2.Environment:
    """The one Jinja2 setup for every template: undefined names fail, whitespace as written,
    `c_double` for round-trip exact literals."""
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATES)),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )
    env.filters["c_double"] = c_double
    return env


def _block_context(blk: Block, defs_sha: str, ts_s: float) -> dict[str, Any]:
    lines = [ln.rstrip() for ln in blk.doc.strip().splitlines()]
    return {
        "c": blk.c_name,
        "C": blk.c_name.upper(),
        "guard": f"{blk.c_name.upper()}_H",
        "f": blk.function.name(),
        "prefix": f"{blk.c_name}_casadi",
        "title": lines[0] if lines else blk.name,
        "doc_lines": [ln.replace("*/", "* /") for ln in lines[1:]],
        "paper": blk.paper or "-",
        "n_ops": int(blk.function.n_instructions()),
        "definition_sha256": defs_sha,
        "ts_s": c_double(ts_s),
        "inputs": blk.inputs,
        "outputs": blk.outputs,
        "states": [
            {"name": s.name, "unit": s.unit, "doc": s.doc, "initial_c": c_double(s.initial)}
            for s in blk.states
        ],
        "params": [
            {
                "name": p.name,
                "unit": p.unit,
                "value_c": c_double(p.value),
                "lo_c": c_double(p.lo),
                "hi_c": c_double(p.hi),
            }
            for p in blk.params
        ],
    }


REAL_TYPES = {"double": 8, "float": 4}


def _casadi_sources(blk: Block, out_dir: Path, real: str) -> list[str]:
    stem = f"{blk.c_name}_casadi"
    cg = ca.CodeGenerator(f"{stem}.c", {**CASADI_OPTIONS, "casadi_real": real})
    cg.add(blk.function)
    cg.generate(str(out_dir) + "/")
    return [f"{stem}.c", f"{stem}.h"]


def generate(defs: Definitions, out_dir: Path, real: str = "double") -> Generated:
    """Write the whole tree into `out_dir`, return the manifest.

    `out_dir` must be new, empty, or hold a previous generation and nothing else: the tree
    is written beside it and swapped in, so a failed generation leaves the old one whole and
    nothing that sewt did not write is ever deleted.

    `real="float"` is for MCUs without a double FPU: the same code in single precision.
    Only the double build is claimed bit-exact; a float build is verified with tolerances.
    """
    if real not in REAL_TYPES:
        raise ValueError(f"real type must be one of {sorted(REAL_TYPES)}, got {real!r}")
    target = out_dir.resolve() if out_dir.is_symlink() else out_dir
    check_replaceable(target)
    work = _sibling(target, "new")
    try:
        _mkdir(work)
        manifest = _write_tree(defs, work, real)
        _swap_in(work, target)
    finally:
        shutil.rmtree(work, ignore_errors=True)  # only ever our own temporary tree
    return Generated(out_dir, manifest)


def _files_under(root: Path) -> Iterator[str]:
    for path in sorted(root.rglob("*")):
        if not path.is_dir():
            yield path.relative_to(root).as_posix()


def check_replaceable(out_dir: Path) -> None:
    """UserError unless `out_dir` is absent, empty, or exactly a previous generation."""
    if not out_dir.exists():
        return
    if not out_dir.is_dir():
        raise UserError(f"{out_dir}: not a directory (--out takes a directory)")
    present = list(_files_under(out_dir))
    if not present:
        return
    previous = read_manifest(out_dir)
    if previous is None or not isinstance(previous.get("files"), dict):
        raise UserError(f"{out_dir}: not empty and holds no previous generation ({MANIFEST}); "
                        "refusing to replace it: choose a new or empty directory")
    foreign = [name for name in present if name != MANIFEST and name not in previous["files"]]
    if foreign:
        raise UserError(f"{out_dir}: holds {len(foreign)} file(s) sewt generate did not write "
                        f"(first: {foreign[0]}); move them or choose another directory")


def _sibling(out_dir: Path, what: str) -> Path:
    return out_dir.parent / f".{out_dir.name}.{what}-{os.getpid()}-{secrets.token_hex(4)}"


def _mkdir(path: Path) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.mkdir()
    except OSError as exc:
        raise UserError(f"{path.parent}: cannot write the generated code there "
                        f"({exc.strerror or exc})") from None


def _swap_in(work: Path, out_dir: Path) -> None:
    """Two renames: `out_dir` is always either the old tree or the new one, never half."""
    if not out_dir.exists():
        os.rename(work, out_dir)
        return
    old = _sibling(out_dir, "old")
    os.rename(out_dir, old)
    try:
        os.rename(work, out_dir)
    except OSError:
        os.rename(old, out_dir)
        raise
    shutil.rmtree(old)  # checked by check_replaceable: only what a generation wrote


def _write_tree(defs: Definitions, out_dir: Path, real: str) -> dict[str, Any]:
    env = template_environment()
    defs_sha = definition_sha256(defs)
    ts_s = defs.config.timing.ts_s
    common = {"version": __version__}
    files: dict[str, str] = {}

    def render(template: str, target: str, **ctx: Any) -> None:
        text = env.get_template(template).render(template=template, **common, **ctx)
        (out_dir / target).write_text(text, encoding="utf-8")
        files[target] = f"template {template}"

    render(
        "types.h.j2",
        "sewt_types.h",
        real=real,
        real_size=REAL_TYPES[real],
        ts_s=c_double(ts_s),
        definition_sha256=defs_sha,
        params_sha256=params_sha256(defs.model),
    )
    contexts = []
    for blk in defs.all_blocks():
        for name in _casadi_sources(blk, out_dir, real):
            files[name] = f"CasADi {ca.__version__} CodeGenerator"
        ctx = _block_context(blk, defs_sha, ts_s)
        contexts.append(ctx)
        render("block.h.j2", f"{blk.c_name}.h", **ctx)
        render("block.c.j2", f"{blk.c_name}.c", **ctx)
    render("verify.h.j2", "sewt_verify.h", blocks=contexts)
    render("verify.c.j2", "sewt_verify.c", blocks=contexts)
    render("ffi.h.j2", "sewt_ffi.h", blocks=contexts)
    (out_dir / "runner").mkdir()
    most = max(len(b.params) + len(b.states) for b in defs.all_blocks())
    render("verify_runner.c.j2", RUNNER_SOURCE, blocks=contexts, max_params_states=max(most, 1))
    # interface code (CAN decoders, PWM tables) — issue 4 adds its renderer here.
    from sewt.codegen.interfaces import render_interfaces

    origin = "sewt.codegen.interfaces (templates can_/pwm_/target_*.j2)"
    for path in render_interfaces(defs, defs.config, out_dir):
        files[path.relative_to(out_dir).as_posix()] = origin

    manifest = {**_manifest(defs, defs_sha, out_dir, files), "real": real}
    (out_dir / MANIFEST).write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    return manifest


def _manifest(
    defs: Definitions, defs_sha: str, out_dir: Path, files: dict[str, str]
) -> dict[str, Any]:
    from sewt.codegen.toolchain import PINNED_CFLAGS, default_cc

    d = defs.design
    return {
        "format": "sewt-manifest/1",
        "sewt_version": __version__,
        "casadi_version": ca.__version__,
        "definition_sha256": defs_sha,
        "generator_sha256": generator_sha256(),
        "params_sha256": params_sha256(defs.model),
        "ts_s": defs.config.timing.ts_s,
        "config": defs.config.model_dump(mode="json"),
        "design": {
            "name": d.name,
            "placeholder": d.placeholder,
            "order": d.order,
            "sha256": d.sha256,
            "metadata": d.metadata,
        },
        "compiler": {"cc": default_cc(), "cflags": PINNED_CFLAGS},
        "blocks": {blk.name: block_manifest(blk) for blk in defs.all_blocks()},
        "files": {
            name: {"sha256": _sha((out_dir / name).read_bytes()), "from": origin}
            for name, origin in sorted(files.items())
        },
    }


def read_manifest(out_dir: Path) -> dict[str, Any] | None:
    path = out_dir / MANIFEST
    if not path.is_file():
        return None
    try:
        return dict(json.loads(path.read_text()))
    except json.JSONDecodeError:
        return None
