"""A2L generation: addresses from the ELF symbol table, checked against DWARF and nm;
limits, units and types from the manifest; the bounds table the slave enforces."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from dataclasses import replace
from pathlib import Path

import pytest

from sewt.codegen.a2l import (
    Extra,
    Image,
    SymbolMap,
    XcpEndpoint,
    build_xcp_program,
    collect_items,
    render_a2l,
    render_xcp_bounds,
)
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import Layout
from sewt.errors import UserError
from sewt.host.xcp_client import A2l

SLAVE_C = Path(__file__).parent / "c" / "xcp_test_slave.c"
SYMBOLS = SymbolMap(
    inputs="sewt_xcp_in",
    outputs="sewt_xcp_out",
    states="sewt_xcp_model.x",
    params="sewt_xcp_params_shadow",
    params_active="sewt_xcp_model.p",
    extras=(Extra("step_counter", "sewt_xcp_step_counter"), Extra("xcp", "sewt_xcp_slave.stats")),
)


@pytest.fixture(scope="module")
def built(
    default_lib: ModelLibrary, default_layout: Layout, tmp_path_factory: pytest.TempPathFactory
) -> tuple[Path, dict]:
    layout = default_layout  # generated once per session (tests/conftest.py)
    exe = build_xcp_program(SLAVE_C, layout.gen, tmp_path_factory.mktemp("a2l_slave"))
    return exe, json.loads((layout.gen / "manifest.json").read_text())


def nm_symbols(exe: Path) -> dict[str, int]:
    out = subprocess.run(["nm", str(exe)], capture_output=True, text=True, check=True).stdout
    return {p[2]: int(p[0], 16) for p in (ln.split() for ln in out.splitlines()) if len(p) == 3}


@pytest.mark.skipif(shutil.which("nm") is None, reason="binutils nm not installed")
def test_addresses_agree_with_nm(built: tuple[Path, dict]) -> None:
    exe, manifest = built
    syms = nm_symbols(exe)
    a2l = A2l.parse(
        render_a2l(manifest, collect_items(manifest, Image(exe), SYMBOLS), XcpEndpoint())
    )
    model = manifest["blocks"]["model"]
    for group, symbol in (("inputs", "sewt_xcp_in"), ("outputs", "sewt_xcp_out")):
        for i, s in enumerate(model[group]):
            assert a2l[s["name"]].address == syms[symbol] + 8 * i, s["name"]
    for i, p in enumerate(model["params"]):
        assert a2l[p["name"]].address == syms["sewt_xcp_params_shadow"] + 8 * i
        assert a2l[p["name"]].kind == "CHARACTERISTIC"
    # states and active parameters are members of sewt_model_t: x first, p right after it
    n_x = len(model["states"])
    assert a2l[model["states"][0]["name"]].address == syms["sewt_xcp_model"]
    assert a2l[model["params"][0]["name"] + "_active"].address == syms["sewt_xcp_model"] + 8 * n_x
    assert a2l["step_counter"].address == syms["sewt_xcp_step_counter"]
    assert a2l["step_counter"].datatype == "ULONG"


def test_a2l_describes_every_signal_with_type_unit_and_limits(built: tuple[Path, dict]) -> None:
    exe, manifest = built
    text = render_a2l(
        manifest,
        collect_items(manifest, Image(exe), SYMBOLS),
        XcpEndpoint(host="10.0.0.2", port=5601),
    )
    a2l = A2l.parse(text)
    model = manifest["blocks"]["model"]
    for group in ("inputs", "outputs", "states"):
        for s in model[group]:
            sig = a2l[s["name"]]
            assert (sig.kind, sig.datatype, sig.unit) == ("MEASUREMENT", "FLOAT64_IEEE", s["unit"])
    for p in model["params"]:
        sig = a2l[p["name"]]
        assert (sig.datatype, sig.unit) == ("FLOAT64_IEEE", p["unit"])
        assert (sig.lo, sig.hi) == (p["lo"], p["hi"])  # exact: printed with 17 digits
    assert (a2l.host, a2l.port) == ("10.0.0.2", 5601)
    assert a2l.events == {"step_1kHz": 0}
    assert text.count("/begin") == text.count("/end")
    assert "IF_DATA XCP" in text and "XCP_ON_UDP_IP" in text and "TIMESTAMP_SUPPORTED" in text


def test_a2l_is_deterministic(built: tuple[Path, dict]) -> None:
    exe, manifest = built
    texts = {
        render_a2l(manifest, collect_items(manifest, Image(exe), SYMBOLS), XcpEndpoint())
        for _ in range(2)
    }
    assert len(texts) == 1


def test_layout_mismatch_with_the_manifest_is_an_error(built: tuple[Path, dict]) -> None:
    exe, manifest = built
    swapped = json.loads(json.dumps(manifest))
    params = swapped["blocks"]["model"]["params"]
    params[0], params[1] = params[1], params[0]
    with pytest.raises(UserError, match="not a double at offset 0"):
        collect_items(swapped, Image(exe), SYMBOLS)
    fewer = json.loads(json.dumps(manifest))
    fewer["blocks"]["model"]["outputs"].pop()
    with pytest.raises(UserError, match="bytes, the manifest says"):
        collect_items(fewer, Image(exe), SYMBOLS)


def test_unknown_symbol_and_member_are_errors(built: tuple[Path, dict]) -> None:
    exe, manifest = built
    with pytest.raises(UserError, match="no data symbol 'sewt_nothing'"):
        collect_items(manifest, Image(exe), replace(SYMBOLS, inputs="sewt_nothing"))
    with pytest.raises(UserError, match="no member 'q'"):
        collect_items(manifest, Image(exe), replace(SYMBOLS, states="sewt_xcp_model.q"))


@pytest.mark.skipif(shutil.which("strip") is None, reason="binutils strip not installed")
def test_without_dwarf_member_paths_are_refused(built: tuple[Path, dict], tmp_path: Path) -> None:
    exe, manifest = built
    stripped = tmp_path / "slave_nodebug"
    subprocess.run(["strip", "--strip-debug", "-o", str(stripped), str(exe)], check=True)
    image = Image(stripped)
    assert image.layouts == {}
    with pytest.raises(UserError, match="needs DWARF"):
        collect_items(manifest, image, SYMBOLS)
    # top-level structs still work: their size is checked against the manifest instead
    flat = SymbolMap("sewt_xcp_in", "sewt_xcp_out", "sewt_xcp_in", "sewt_xcp_params_shadow")
    with pytest.raises(UserError, match="bytes, not"):  # inputs used as states: wrong size
        collect_items(manifest, image, flat)


def test_pie_executable_is_refused(tmp_path: Path) -> None:
    src = tmp_path / "pie.c"
    src.write_text("double x[4];\nint main(void) { return (int)x[0]; }\n")
    exe = tmp_path / "pie"
    subprocess.run(["cc", "-fPIE", "-pie", str(src), "-o", str(exe)], check=True)
    with pytest.raises(UserError, match="non-PIE"):
        Image(exe)


def test_bounds_table_is_the_manifest(built: tuple[Path, dict], tmp_path: Path) -> None:
    _, manifest = built
    (_, c_file) = render_xcp_bounds(manifest, tmp_path)
    rows = re.findall(
        r'\{"(\w+)", \(uint32_t\)offsetof\(sewt_model_params_t, (\w+)\), (\S+), (\S+), '
        r'XCP_BOUND_RANGE\},',
        c_file.read_text(),
    )
    params = manifest["blocks"]["model"]["params"]
    assert [r[0] for r in rows] == [p["name"] for p in params]
    assert all(r[0] == r[1] for r in rows)
    for (_, _, lo, hi), p in zip(rows, params, strict=True):
        assert (float(lo), float(hi)) == (p["lo"], p["hi"])


def test_command_line_writes_the_a2l(built: tuple[Path, dict], tmp_path: Path) -> None:
    from sewt.codegen.a2l import main

    exe, manifest = built
    gen = tmp_path / "gen"
    gen.mkdir()
    (gen / "manifest.json").write_text(json.dumps(manifest))
    symbols = tmp_path / "map.json"
    symbols.write_text(
        json.dumps(
            {
                "inputs": "sewt_xcp_in",
                "outputs": "sewt_xcp_out",
                "states": "sewt_xcp_model.x",
                "params": "sewt_xcp_params_shadow",
                "extras": [{"name": "tet_ns", "path": "sewt_xcp_tet_ns", "unit": "ns"}],
            }
        )
    )
    out = tmp_path / "t.a2l"
    argv = ["--elf", str(exe), "--gen", str(gen), "--symbols", str(symbols), "--out", str(out)]
    assert main([*argv, "--port", "6000"]) == 0
    a2l = A2l.load(out)
    assert a2l.port == 6000 and a2l["tet_ns"].unit == "ns"
    symbols.write_text(json.dumps({"inputs": "nope", "outputs": "", "states": "", "params": ""}))
    assert main(argv) == 1


def test_commands_are_characteristics_of_doubles(built: tuple[Path, dict]) -> None:
    from sewt.codegen.a2l import Command

    exe, manifest = built
    cmd = Command("cmd.arm", "sewt_xcp_host_cmd_shadow.arm_request", 0.0, 1.0, "1")
    a2l = A2l.parse(
        render_a2l(
            manifest,
            collect_items(manifest, Image(exe), replace(SYMBOLS, commands=(cmd,))),
            XcpEndpoint(),
        )
    )
    assert (a2l["cmd.arm"].kind, a2l["cmd.arm"].lo, a2l["cmd.arm"].hi) == ("CHARACTERISTIC", 0, 1)
    bad = Command("cmd.n", "sewt_xcp_step_counter", 0.0, 1.0)
    with pytest.raises(UserError, match="must be a double"):
        collect_items(manifest, Image(exe), replace(SYMBOLS, commands=(bad,)))


_PYA2L_DUMP = """
import json, sys
import pya2l
from pya2l import model
s = pya2l.import_a2l(sys.argv[1], in_memory=True, progress_bar=False)
out = {m.name: [m.ecu_address.address, m.datatype, m.lowerLimit, m.upperLimit]
       for m in s.query(model.Measurement).all()}
out.update({c.name: [c.address, c.deposit, c.lowerLimit, c.upperLimit]
            for c in s.query(model.Characteristic).all()})
open(sys.argv[2], "w").write(json.dumps(out))
"""


def _pya2l(path: Path, out: Path) -> tuple[dict, str]:
    import sys

    res = subprocess.run(
        [sys.executable, "-c", _PYA2L_DUMP, str(path), str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0, res.stderr[-2000:]
    return json.loads(out.read_text()), res.stdout + res.stderr


def test_an_independent_a2l_parser_reads_it_without_errors(
    built: tuple[Path, dict], tmp_path: Path
) -> None:
    """pya2ldb (ASAP2 grammar, C++ parser) on our A2L: no error, same addresses and limits.
    And it does complain about a broken copy, so its silence means something."""
    pytest.importorskip("pya2l")
    exe, manifest = built
    items = collect_items(manifest, Image(exe), SYMBOLS)
    text = render_a2l(manifest, items, XcpEndpoint())
    good = tmp_path / "good.a2l"
    good.write_text(text, encoding="ascii")
    parsed, log = _pya2l(good, tmp_path / "good.json")
    assert "[error]" not in log, log[-3000:]
    for it in items:
        addr, _, lo, hi = parsed[it.name]
        assert (addr, lo, hi) == (it.address, it.lo, it.hi), it.name
    bad = tmp_path / "bad.a2l"
    bad.write_text(text.replace("FLOAT64_IEEE CM_", "FLOAT65_IEEE CM_", 1), encoding="ascii")
    _, log = _pya2l(bad, tmp_path / "bad.json")
    assert "[error]" in log
