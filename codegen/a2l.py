"""A2L (ASAM MCD-2 MC) for the XCP slave, with addresses from the built executable.

What the A2L describes comes from the manifest (every model input, output, state and
parameter with its unit and limits); where each one lives comes from the ELF file of a
non-PIE build (`-no-pie`, so symbol values are the absolute run-time addresses XCP uses):

* the symbol table gives each variable's address (`SymbolMap` names the variables);
* field offsets follow the manifest's order (every struct is float64 fields in that order);
* the DWARF debug information (`-g`), when present, must agree with that: every member's
  name, offset and size is checked, and a mismatch is an error, not a warning.

The same manifest gives the slave its bounds table (`render_xcp_bounds`): the A2L limits
and the limits the target enforces on DOWNLOAD are one set of numbers.
"""

from __future__ import annotations

import re
import unicodedata
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jinja2

from sewt import __version__
from sewt.errors import UserError

FLOAT64 = "FLOAT64_IEEE"
F64_MAX = 1.7976931348623157e308
# A2L datatype for a DWARF base type: (byte size, signed/unsigned/float).
_BASE_TYPES = {
    (1, "u"): ("UBYTE", 0, 255),
    (1, "s"): ("SBYTE", -128, 127),
    (2, "u"): ("UWORD", 0, 65535),
    (2, "s"): ("SWORD", -32768, 32767),
    (4, "u"): ("ULONG", 0, 4294967295),
    (4, "s"): ("SLONG", -2147483648, 2147483647),
    (8, "u"): ("A_UINT64", 0, 18446744073709551615),
    (8, "s"): ("A_INT64", -9223372036854775808, 9223372036854775807),
    (4, "f"): ("FLOAT32_IEEE", -3.4028234663852886e38, 3.4028234663852886e38),
    (8, "f"): (FLOAT64, -F64_MAX, F64_MAX),
}


@dataclass(frozen=True)
class Extra:
    """A further variable to measure (supervisor state, TET, XCP counters, ...).

    `path` is `symbol` or `symbol.member.member`; a struct is expanded into one measurement
    per member, named `name.member`. Its type comes from DWARF.
    """

    name: str
    path: str
    unit: str = ""
    doc: str = ""


@dataclass(frozen=True)
class Command:
    """A writable float64 of the runtime (arming request, references, switches): a
    CHARACTERISTIC at `path`, the shadow of a calibration segment whose C bounds table must
    carry the same [lo, hi]."""

    name: str
    path: str
    lo: float
    hi: float
    unit: str = ""
    doc: str = ""


@dataclass(frozen=True)
class SymbolMap:
    """Where the runtime keeps the model's structs: `symbol` or `symbol.member` paths."""

    inputs: str
    outputs: str
    states: str
    params: str  # the calibration shadow: what DOWNLOAD writes (CHARACTERISTIC addresses)
    params_active: str | None = None  # what the model reads, measured as NAME_active
    extras: Sequence[Extra] = ()
    commands: Sequence[Command] = ()


@dataclass(frozen=True)
class XcpEndpoint:
    host: str = "127.0.0.1"
    port: int = 5555
    event_name: str = "step_1kHz"
    event_channel: int = 0
    cycle_ms: int = 1
    max_cto: int = 252
    max_dto: int = 1024


@dataclass(frozen=True)
class Item:
    """One MEASUREMENT or CHARACTERISTIC as written to the A2L."""

    name: str
    kind: str  # "measurement" | "characteristic"
    group: str
    address: int
    datatype: str
    unit: str
    doc: str
    lo: float
    hi: float
    default: float | None = None


# ---- the ELF side ------------------------------------------------------------------------


@dataclass
class Member:
    offset: int
    size: int
    base: tuple[int, str] | None  # (size, encoding letter) for base types, None otherwise
    members: dict[str, Member] = field(default_factory=dict)


class Image:
    """Symbols and (if built with -g) DWARF layouts of one non-PIE executable."""

    def __init__(self, elf_path: Path) -> None:
        from elftools.elf.elffile import ELFFile
        from elftools.elf.sections import SymbolTableSection

        self.path = elf_path
        with elf_path.open("rb") as fh:
            elf = ELFFile(fh)
            if elf.header["e_type"] != "ET_EXEC":
                raise UserError(
                    f"{elf_path}: is {elf.header['e_type']}, not a non-PIE executable: link with"
                    " -no-pie so A2L addresses are absolute"
                )
            self.symbols: dict[str, tuple[int, int]] = {}
            self.ambiguous: set[str] = set()  # two file-static variables of the same name
            for sec in elf.iter_sections():
                if isinstance(sec, SymbolTableSection):
                    for sym in sec.iter_symbols():
                        if sym["st_info"]["type"] == "STT_OBJECT" and sym.name:
                            if sym.name in self.symbols:
                                self.ambiguous.add(sym.name)
                            self.symbols[sym.name] = (int(sym["st_value"]), int(sym["st_size"]))
            self.layouts: dict[str, Member] = (
                _dwarf_variables(elf, set(self.symbols)) if elf.has_dwarf_info() else {}
            )

    def resolve(self, path: str) -> tuple[int, Member | None]:
        """Absolute address of `symbol.member...` and its DWARF layout (None without -g)."""
        sym, *members = path.split(".")
        if sym in self.ambiguous:
            raise UserError(f"{self.path}: '{sym}' names more than one variable; rename one")
        if sym not in self.symbols:
            raise UserError(f"{self.path}: no data symbol '{sym}' (is it static or optimised out?)")
        addr = self.symbols[sym][0]
        node = self.layouts.get(sym)
        if node is None and members:
            raise UserError(f"{self.path}: '{path}' needs DWARF (-g) to find the member offset")
        for name in members:
            assert node is not None
            if name not in node.members:
                raise UserError(f"{self.path}: '{path}': no member '{name}'")
            node = node.members[name]
            addr += node.offset
        return addr, node


def _strip(die: Any) -> Any:
    """Follow typedef/const/volatile to the type that has a layout."""
    while die is not None and die.tag in (
        "DW_TAG_typedef",
        "DW_TAG_const_type",
        "DW_TAG_volatile_type",
    ):
        if "DW_AT_type" not in die.attributes:
            return None
        die = die.get_DIE_from_attribute("DW_AT_type")
    return die


def _encoding(die: Any) -> str:
    enc = int(die.attributes["DW_AT_encoding"].value)
    return "f" if enc == 0x04 else ("s" if enc in (0x05, 0x06) else "u")


def _layout(die: Any, offset: int, depth: int = 0) -> Member:
    die = _strip(die)
    if die is None or depth > 8:
        return Member(offset, 0, None)
    size = (
        int(die.attributes["DW_AT_byte_size"].value) if "DW_AT_byte_size" in die.attributes else 0
    )
    if die.tag == "DW_TAG_base_type":
        return Member(offset, size, (size, _encoding(die)))
    node = Member(offset, size, None)
    if die.tag == "DW_TAG_structure_type":
        for child in die.iter_children():
            if child.tag != "DW_TAG_member" or "DW_AT_name" not in child.attributes:
                continue
            loc = child.attributes.get("DW_AT_data_member_location")
            off = int(loc.value) if loc is not None and isinstance(loc.value, int) else 0
            name = child.attributes["DW_AT_name"].value.decode()
            node.members[name] = _layout(child.get_DIE_from_attribute("DW_AT_type"), off, depth + 1)
    return node


def _dwarf_variables(elf: Any, wanted: set[str]) -> dict[str, Member]:
    out: dict[str, Member] = {}
    for cu in elf.get_dwarf_info().iter_CUs():
        for die in cu.get_top_DIE().iter_children():
            if die.tag != "DW_TAG_variable" or "DW_AT_name" not in die.attributes:
                continue
            name = die.attributes["DW_AT_name"].value.decode()
            if name in wanted and name not in out and "DW_AT_type" in die.attributes:
                out[name] = _layout(die.get_DIE_from_attribute("DW_AT_type"), 0)
    return out


# ---- the manifest side -------------------------------------------------------------------


def model_block(manifest: Mapping[str, Any]) -> dict[str, Any]:
    try:
        return dict(manifest["blocks"]["model"])
    except KeyError as exc:
        raise UserError("manifest: no 'blocks.model' entry (run 'sewt generate')") from exc


def _limits(sig: Mapping[str, Any]) -> tuple[float, float]:
    lo, hi = sig.get("lo"), sig.get("hi")
    return (float(lo) if lo is not None else -F64_MAX, float(hi) if hi is not None else F64_MAX)


def _check_struct(image: Image, path: str, names: list[str], node: Member | None) -> None:
    """The manifest's order (float64 fields, 8 bytes apart) must be the binary's layout."""
    sym = path.split(".")[0]
    size = 8 * len(names)
    if node is None:
        if "." not in path and image.symbols[sym][1] != size:
            raise UserError(f"{image.path}: '{sym}' is {image.symbols[sym][1]} bytes, not {size}")
        return
    if node.size != size:
        raise UserError(f"{image.path}: '{path}' is {node.size} bytes, the manifest says {size}")
    for i, name in enumerate(names):
        m = node.members.get(name)
        if m is None or m.offset != 8 * i or m.base != (8, "f"):
            raise UserError(
                f"{image.path}: '{path}.{name}' is not a double at offset {8 * i} "
                f"(DWARF: {m.offset if m else 'missing'})"
            )


def _struct_items(
    image: Image,
    path: str,
    signals: list[dict[str, Any]],
    kind: str,
    group: str,
    suffix: str = "",
) -> list[Item]:
    base, node = image.resolve(path)
    _check_struct(image, path, [s["name"] for s in signals], node)
    items = []
    for i, s in enumerate(signals):
        lo, hi = _limits(s)
        default = s.get("value", s.get("initial"))
        items.append(
            Item(
                name=s["name"] + suffix,
                kind=kind,
                group=group,
                address=base + 8 * i,
                datatype=FLOAT64,
                unit=str(s.get("unit", "")),
                doc=str(s.get("doc", "")),
                lo=lo,
                hi=hi,
                default=float(default) if default is not None else None,
            )
        )
    return items


def _leaves(name: str, addr: int, node: Member) -> Iterator[tuple[str, int, Member]]:
    if node.base is not None:
        yield name, addr, node
        return
    for member, child in node.members.items():
        yield from _leaves(f"{name}.{member}", addr + child.offset, child)


def _extra_items(image: Image, extra: Extra) -> list[Item]:
    addr, node = image.resolve(extra.path)
    if node is None:
        raise UserError(f"{image.path}: extra '{extra.path}' needs DWARF (-g) for its type")
    items = []
    for name, a, leaf in _leaves(extra.name, addr, node):
        assert leaf.base is not None
        if leaf.base not in _BASE_TYPES:
            raise UserError(f"{image.path}: '{name}': unsupported type {leaf.base}")
        datatype, lo, hi = _BASE_TYPES[leaf.base]
        items.append(
            Item(name, "measurement", "runtime", a, datatype, extra.unit, extra.doc, lo, hi)
        )
    return items


def _command_item(image: Image, cmd: Command) -> Item:
    addr, node = image.resolve(cmd.path)
    if node is None or node.base != (8, "f"):
        raise UserError(f"{image.path}: command '{cmd.path}' must be a double (and needs -g)")
    return Item(
        cmd.name, "characteristic", "commands", addr, FLOAT64, cmd.unit, cmd.doc, cmd.lo, cmd.hi
    )


def collect_items(manifest: Mapping[str, Any], image: Image, symbols: SymbolMap) -> list[Item]:
    """Every measurement and characteristic with its verified address."""
    model = model_block(manifest)
    items = [
        *_struct_items(image, symbols.inputs, model["inputs"], "measurement", "inputs"),
        *_struct_items(image, symbols.outputs, model["outputs"], "measurement", "outputs"),
        *_struct_items(image, symbols.states, model["states"], "measurement", "states"),
        *_struct_items(image, symbols.params, model["params"], "characteristic", "parameters"),
    ]
    if symbols.params_active:
        items += _struct_items(
            image, symbols.params_active, model["params"], "measurement", "active", "_active"
        )
    for extra in symbols.extras:
        items += _extra_items(image, extra)
    items += [_command_item(image, c) for c in symbols.commands]
    seen: dict[str, Item] = {}
    for it in items:
        if it.name in seen:
            raise UserError(f"A2L: '{it.name}' would be defined twice ({seen[it.name].group})")
        seen[it.name] = it
    return items


# ---- rendering ---------------------------------------------------------------------------


def _environment() -> jinja2.Environment:
    """The one Jinja2 environment of sewt's generators (StrictUndefined, trim/lstrip blocks)."""
    from sewt.codegen.generate import template_environment

    return template_environment()


def a2l_number(value: float) -> str:
    """Round-trip exact (17 significant digits) and always a valid A2L float."""
    return f"{float(value):.17g}"


def _ident(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_]", "_", text) or "_"


def _quote(text: str) -> str:
    """An A2L string: ASCII (A2L tools read latin-1 or ASCII), quotes and backslashes escaped."""
    ascii_text = unicodedata.normalize("NFKD", text).encode("ascii", "replace").decode()
    return ascii_text.replace("\\", "\\\\").replace('"', '\\"')


def compu_names(units: Sequence[str]) -> dict[str, str]:
    """One COMPU_METHOD per unit; distinct units never share a name ("N*m" vs "N/m")."""
    names: dict[str, str] = {}
    for unit in sorted(set(units)):
        base = "CM_" + _ident(unit or "none")
        name, k = base, 1
        while name in names.values():
            name, k = f"{base}_{k}", k + 1
        names[unit] = name
    return names


def render_a2l(
    manifest: Mapping[str, Any],
    items: Sequence[Item],
    endpoint: XcpEndpoint,
    project: str = "sewt",
) -> str:
    cm = compu_names([it.unit for it in items])
    groups: dict[str, dict[str, Any]] = {}
    for it in items:
        g = groups.setdefault(it.group, {"ref": "REF_MEASUREMENT", "members": []})
        g["members"].append(it.name)
        if it.kind == "characteristic":
            g["ref"] = "REF_CHARACTERISTIC"  # a group holds one kind (parameters, commands)
    ctx = {
        "template": "a2l.j2",
        "version": __version__,
        "project": _ident(project),
        "definition_sha256": manifest.get("definition_sha256", ""),
        "params_sha256": manifest.get("params_sha256", ""),
        "ep": endpoint,
        "compu": [{"name": name, "unit": _quote(u)} for u, name in cm.items()],
        "groups": groups,
        "items": [
            {
                "name": it.name,
                "kind": it.kind,
                "doc": _quote(it.doc),
                "address": f"0x{it.address:X}",
                "datatype": it.datatype,
                "record_layout": f"RL_{it.datatype}",
                "compu": cm[it.unit],
                "unit": _quote(it.unit),
                "lo": a2l_number(it.lo) if it.datatype.startswith("FLOAT") else str(int(it.lo)),
                "hi": a2l_number(it.hi) if it.datatype.startswith("FLOAT") else str(int(it.hi)),
            }
            for it in items
        ],
        "datatypes": sorted({it.datatype for it in items}),
    }
    return _environment().get_template("a2l.j2").render(**ctx)


def generate_a2l(
    manifest: Mapping[str, Any],
    elf_path: Path,
    symbols: SymbolMap,
    out_path: Path,
    endpoint: XcpEndpoint | None = None,
) -> list[Item]:
    """Write the A2L for the executable at `elf_path`; return what it describes."""
    image = Image(elf_path)
    items = collect_items(manifest, image, symbols)
    out_path.write_text(render_a2l(manifest, items, endpoint or XcpEndpoint()), encoding="ascii")
    return items


def render_xcp_bounds(manifest: Mapping[str, Any], out_dir: Path) -> list[Path]:
    """Write sewt_xcp_bounds.{h,c}: the slave's [lo, hi] per parameter, from the manifest."""
    from sewt.codegen.generate import c_double

    model = model_block(manifest)
    params = [
        {"name": p["name"], "lo_c": c_double(float(p["lo"])), "hi_c": c_double(float(p["hi"])),
         "switch": bool(p.get("switch", False))}  # a boolean parameter: exactly lo or hi
        for p in model["params"]
    ]
    env = _environment()
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for template, target in (
        ("xcp_bounds.h.j2", "sewt_xcp_bounds.h"),
        ("xcp_bounds.c.j2", "sewt_xcp_bounds.c"),
    ):
        text = env.get_template(template).render(
            template=template,
            version=__version__,
            definition_sha256=manifest.get("definition_sha256", ""),
            params=params,
        )
        path = out_dir / target
        path.write_text(text, encoding="utf-8")
        written.append(path)
    return written


# ---- building an executable the A2L can describe -----------------------------------------

# Non-PIE so symbol values are run-time addresses; -g so the layout can be verified. Neither
# changes the generated arithmetic (the pinned flags stay as they are).
NOPIE_FLAGS = ["-g", "-fno-pie", "-no-pie"]
POSIX_FLAGS = ["-D_POSIX_C_SOURCE=200809L"]


def compile_executable(
    sources: Sequence[Path],
    include_dirs: Sequence[Path],
    out: Path,
    cc: str | None = None,
    extra_flags: Sequence[str] = (),
) -> Path:
    """Compile and link `sources` with the pinned flags into a non-PIE executable.

    `extra_flags` go to every compile and the link (tests: sanitizers)."""
    import subprocess
    from concurrent.futures import ThreadPoolExecutor

    from sewt.codegen.build import CASADI_EXTRA, PINNED_CFLAGS, default_cc

    cc = cc or default_cc()
    obj_dir = out.parent / f"{out.name}.obj"
    obj_dir.mkdir(parents=True, exist_ok=True)
    incs = [f"-I{d}" for d in include_dirs]

    def one(src: Path) -> Path:
        extra = CASADI_EXTRA if src.stem.endswith("_casadi") else []
        obj = obj_dir / f"{src.parent.name}_{src.stem}.o"
        cmd = [cc, *PINNED_CFLAGS, *extra, *POSIX_FLAGS, "-g", "-fno-pie", *extra_flags, *incs]
        cmd += ["-c", str(src)]
        res = subprocess.run([*cmd, "-o", str(obj)], capture_output=True, text=True, check=False)
        if res.returncode != 0:
            raise UserError(f"{src}: compilation failed:\n{res.stderr.strip()}")
        return obj

    with ThreadPoolExecutor(max_workers=2) as pool:
        objects = list(pool.map(one, sources))
    link = [cc, *NOPIE_FLAGS, *extra_flags, "-o", str(out), *map(str, objects), "-lm"]
    res = subprocess.run(link, capture_output=True, text=True, check=False)
    if res.returncode != 0:
        raise UserError(f"linking {out} failed:\n{res.stderr.strip()}")
    return out


def xcp_sources() -> list[Path]:
    """The slave's C files (target_c/xcp)."""
    from sewt.paths import TARGET_C

    return sorted((TARGET_C / "xcp").glob("*.c"))


def build_xcp_program(
    main: Path,
    gen_dir: Path,
    out_dir: Path,
    cc: str | None = None,
    extra_flags: Sequence[str] = (),
) -> Path:
    """`main` linked with the generated model, the bounds table and the XCP slave, non-PIE.

    The bounds table is rendered from gen_dir's manifest into out_dir first. Returns the
    executable out_dir/<main stem>."""
    import json

    from sewt.paths import TARGET_C

    manifest = json.loads((gen_dir / "manifest.json").read_text())
    bounds = [p for p in render_xcp_bounds(manifest, out_dir) if p.suffix == ".c"]
    sources = [
        main,
        gen_dir / "sewt_model.c",
        gen_dir / "sewt_model_casadi.c",
        *bounds,
        *xcp_sources(),
    ]
    incs = [gen_dir, TARGET_C / "xcp", out_dir]
    return compile_executable(sources, incs, out_dir / main.stem, cc, extra_flags)


def main(argv: Sequence[str] | None = None) -> int:
    """`python -m sewt.codegen.a2l --elf EXE --gen build/gen --symbols map.json --out X.a2l`.

    map.json holds the SymbolMap fields, e.g. {"inputs": "target.in", "outputs":
    "target.out", "states": "target.model.x", "params": "target.params_shadow",
    "params_active": "target.model.p", "extras": [{"name": "tet_ns", "path": "..."}]}."""
    import argparse
    import json

    ap = argparse.ArgumentParser(prog="python -m sewt.codegen.a2l", description=main.__doc__)
    ap.add_argument("--elf", type=Path, required=True)
    ap.add_argument("--gen", type=Path, required=True, help="generated code with manifest.json")
    ap.add_argument("--symbols", type=Path, required=True)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, default=5555)
    args = ap.parse_args(argv)
    manifest = json.loads((args.gen / "manifest.json").read_text())
    raw = json.loads(args.symbols.read_text())
    extras = tuple(Extra(**e) for e in raw.pop("extras", []))
    commands = tuple(Command(**c) for c in raw.pop("commands", []))
    symbols = SymbolMap(**raw, extras=extras, commands=commands)
    try:
        items = generate_a2l(
            manifest, args.elf, symbols, args.out, XcpEndpoint(host=args.host, port=args.port)
        )
    except UserError as exc:
        print(f"error: {exc}")
        return 1
    print(f"{args.out}: {len(items)} measurements and characteristics")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
