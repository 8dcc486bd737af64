"""A2L (ASAM MCD-2 MC) for the XCP slave, with addresses from the built executable.

What the A2L describes comes from the manifest (every model input, output, state and
parameter with its unit and limits); where each one lives comes from the ELF file of a
non-PIE build (`-no-pie`, so symbol values are the absolute run-time addresses XCP uses):

* the symbol table gives each variable's address (`SymbolMap` names the variables);
* field offsets follow the manifest's order (every struct is float64 fields in that order);
* the DWARF debug information (`-g`), when present, must agree with that: every member's
  name, offset and size is checked, and a mismatch is an error, not a warning.

The same manifest gives the slave its bounds tables (codegen/xcp_bounds.py): the A2L limits
and the limits the target enforces on DOWNLOAD are one set of numbers. Building the
executables themselves is codegen/xcp_program.py's (and codegen/toolchain.py's).
"""

from __future__ import annotations

import re
import unicodedata
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jinja2

from sewt import __version__, atomic
from sewt.codegen.a2l_docs import implicit_unit, leaf_doc, runtime_docs
from sewt.codegen.xcp_bounds import model_block
from sewt.errors import UserError

FLOAT64 = "FLOAT64_IEEE"
# The slave's DAQ list count (XCP_MAX_DAQ_LISTS in target_c/xcp/xcp_slave.h; the tests
# compare the two): the A2L's DAQ and EVENT say what the slave allocates.
MAX_DAQ_LISTS = 8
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
    epk: str | None = None  # the EPK string in target memory (ADDR_EPK; GET_ID answers it)
    extras: Sequence[Extra] = ()
    commands: Sequence[Command] = ()


@dataclass(frozen=True)
class XcpEndpoint:
    host: str = "127.0.0.1"
    port: int = 5555
    protocol: str = "UDP"  # "UDP" (XCP_ON_UDP_IP) or "TCP" (XCP_ON_TCP_IP)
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
            self.sections = [
                (int(sec["sh_addr"]), sec.data()) for sec in elf.iter_sections()
                if sec["sh_addr"] and sec["sh_type"] == "SHT_PROGBITS"
            ]

    def read(self, addr: int, size: int) -> bytes | None:
        """The initial bytes at [addr, addr+size) of the image (None outside its data)."""
        for base, data in self.sections:
            if base <= addr and addr + size <= base + len(data):
                return bytes(data[addr - base : addr - base + size])
        return None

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


def _owners(manifest: Mapping[str, Any]) -> dict[str, str]:
    """Which block (other than the chained model) defines each parameter."""
    owners: dict[str, str] = {}
    for block, body in manifest.get("blocks", {}).items():
        if block != "model":
            for p in body.get("params", []):
                owners.setdefault(p["name"], block)
    return owners


def _param_doc(name: str, owner: str, active: bool) -> str:
    """A parameter without a doc in its definition: say whose it is and which copy this is."""
    copy = ("as the model uses it (active copy)" if active
            else "(calibration shadow: XCP writes here, committed at a step boundary)")
    return f"{owner or 'model'} parameter {name} {copy}"


def _struct_items(
    image: Image,
    path: str,
    signals: list[dict[str, Any]],
    kind: str,
    group: str,
    suffix: str = "",
    owners: Mapping[str, str] | None = None,
) -> list[Item]:
    base, node = image.resolve(path)
    _check_struct(image, path, [s["name"] for s in signals], node)
    items = []
    for i, s in enumerate(signals):
        doc = str(s.get("doc", ""))
        if not doc and owners is not None:
            doc = _param_doc(s["name"], owners.get(s["name"], ""), bool(suffix))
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
                doc=doc,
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


def _extra_items(image: Image, extra: Extra, docs: Mapping[str, tuple[str, str]]) -> list[Item]:
    """One measurement per leaf; a struct's members get their own unit and description."""
    addr, node = image.resolve(extra.path)
    if node is None:
        raise UserError(f"{image.path}: extra '{extra.path}' needs DWARF (-g) for its type")
    items = []
    for name, a, leaf in _leaves(extra.name, addr, node):
        assert leaf.base is not None
        if leaf.base not in _BASE_TYPES:
            raise UserError(f"{image.path}: '{name}': unsupported type {leaf.base}")
        datatype, lo, hi = _BASE_TYPES[leaf.base]
        if name == extra.name:  # a scalar extra: its own unit and text
            unit, doc = implicit_unit(name, extra.unit), extra.doc or name
        else:
            unit, doc = leaf_doc(docs, name, extra.unit, extra.doc)
        items.append(Item(name, "measurement", "runtime", a, datatype, unit, doc, lo, hi))
    return items


def _command_item(image: Image, cmd: Command) -> Item:
    addr, node = image.resolve(cmd.path)
    if node is None or node.base != (8, "f"):
        raise UserError(f"{image.path}: command '{cmd.path}' must be a double (and needs -g)")
    return Item(cmd.name, "characteristic", "commands", addr, FLOAT64,
                implicit_unit(cmd.name, cmd.unit), cmd.doc, cmd.lo, cmd.hi)


def epk_of(manifest: Mapping[str, Any]) -> str:
    """The EPK: which definitions and which built-in parameters (both sha256, hex)."""
    return f"{manifest.get('definition_sha256', '')}/{manifest.get('params_sha256', '')}"


def epk_address(manifest: Mapping[str, Any], image: Image, symbols: SymbolMap) -> int | None:
    """ADDR_EPK, after checking that the image holds exactly the manifest's EPK there."""
    if symbols.epk is None:
        return None
    addr, _ = image.resolve(symbols.epk)
    want = epk_of(manifest).encode("ascii") + b"\0"
    have = image.read(addr, len(want))
    if have != want:
        raise UserError(f"{image.path}: '{symbols.epk}' holds {have!r}, the manifest's EPK is "
                        f"{want!r}: rebuild the executable from this generation")
    return addr


def collect_items(manifest: Mapping[str, Any], image: Image, symbols: SymbolMap) -> list[Item]:
    """Every measurement and characteristic with its verified address."""
    model = model_block(manifest)
    owners = _owners(manifest)
    items = [
        *_struct_items(image, symbols.inputs, model["inputs"], "measurement", "inputs"),
        *_struct_items(image, symbols.outputs, model["outputs"], "measurement", "outputs"),
        *_struct_items(image, symbols.states, model["states"], "measurement", "states"),
        *_struct_items(image, symbols.params, model["params"], "characteristic", "parameters",
                       owners=owners),
    ]
    if symbols.params_active:
        items += _struct_items(image, symbols.params_active, model["params"], "measurement",
                               "active", "_active", owners)
    docs = runtime_docs(manifest) if "config" in manifest else {}
    for extra in symbols.extras:
        items += _extra_items(image, extra, docs)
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
    addr_epk: int | None = None,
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
        "transport": _transport_block(endpoint),
        "epk": _quote(epk_of(manifest)),
        "addr_epk": f"0x{addr_epk:X}" if addr_epk is not None else None,
        "max_daq_lists": MAX_DAQ_LISTS,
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
    addr = epk_address(manifest, image, symbols)
    text = render_a2l(manifest, items, endpoint or XcpEndpoint(), addr_epk=addr)
    atomic.write_text(out_path, text, "ascii")
    return items


# ---- the endpoint of a running target ---------------------------------------------------

_TRANSPORT = re.compile(
    r"^( *)/begin XCP_ON_(?:UDP|TCP)_IP\n.*?^ */end XCP_ON_(?:UDP|TCP)_IP\n", re.S | re.M)


def _transport_block(ep: XcpEndpoint, indent: str = "      ") -> str:
    """IF_DATA XCP_ON_UDP_IP / XCP_ON_TCP_IP: transport layer version 1.0, port, address."""
    proto = ep.protocol.upper()
    if proto not in ("UDP", "TCP"):
        raise UserError(f"XCP transport {ep.protocol!r}: expected UDP or TCP")
    return (f"{indent}/begin XCP_ON_{proto}_IP\n"
            f"{indent}  0x0100 {int(ep.port)} ADDRESS \"{_quote(ep.host)}\"\n"
            f"{indent}/end XCP_ON_{proto}_IP\n")


def with_endpoint(a2l_text: str, endpoint: XcpEndpoint) -> str:
    """The A2L of a build with the endpoint a running target serves (the session A2L):
    only the transport block changes; addresses, EPK and limits stay the build's."""
    matches = list(_TRANSPORT.finditer(a2l_text))
    if len(matches) != 1:
        raise UserError("A2L: expected exactly one XCP_ON_UDP_IP/XCP_ON_TCP_IP block, found "
                        f"{len(matches)} (not an A2L written by sewt build?)")
    m = matches[0]
    block = _transport_block(endpoint, m.group(1))
    return a2l_text[: m.start()] + block + a2l_text[m.end():]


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
    ap.add_argument("--protocol", choices=["UDP", "TCP"], default="UDP")
    args = ap.parse_args(argv)
    manifest = json.loads((args.gen / "manifest.json").read_text())
    raw = json.loads(args.symbols.read_text())
    extras = tuple(Extra(**e) for e in raw.pop("extras", []))
    commands = tuple(Command(**c) for c in raw.pop("commands", []))
    symbols = SymbolMap(**raw, extras=extras, commands=commands)
    try:
        items = generate_a2l(
            manifest, args.elf, symbols, args.out, XcpEndpoint(host=args.host, port=args.port,
                                                      protocol=args.protocol)
        )
    except UserError as exc:
        print(f"error: {exc}")
        return 1
    print(f"{args.out}: {len(items)} measurements and characteristics")
    return 0


# Moved by job; importable from here as before (tests and harnesses import them so).
from sewt.codegen.toolchain import POSIX_FLAGS  # noqa: E402
from sewt.codegen.xcp_bounds import render_xcp_bounds  # noqa: E402
from sewt.codegen.xcp_program import (  # noqa: E402
    NOPIE_FLAGS,
    build_xcp_program,
    compile_executable,
    xcp_sources,
)

__all__ = ["NOPIE_FLAGS", "POSIX_FLAGS", "build_xcp_program", "compile_executable",
           "render_xcp_bounds", "xcp_sources"]

if __name__ == "__main__":
    raise SystemExit(main())
