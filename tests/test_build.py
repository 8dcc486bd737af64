"""The build: pinned flags recorded, compiler selectable, stale builds redone."""

from __future__ import annotations

import shutil

import pytest

from sewt.codegen.build import PINNED_CFLAGS, read_build
from sewt.codegen.config import Config
from sewt.codegen.pipeline import Layout, ensure_built
from sewt.errors import UserError


def test_build_records_pinned_flags_and_compiler(default_lib, default_layout) -> None:
    built = read_build(default_layout.lib)
    assert built is not None and built.library.is_file()
    assert built.info["cflags"] == PINNED_CFLAGS
    assert "-ffp-contract=off" in PINNED_CFLAGS and "-Werror" in PINNED_CFLAGS
    assert built.info["extra_cflags"] == []


def test_up_to_date_build_is_reused_and_config_change_rebuilds(tmp_path) -> None:
    layout = Layout(tmp_path)
    first = ensure_built(Config(), layout)
    assert first.regenerated and first.rebuilt
    again = ensure_built(Config(), layout)
    assert not again.regenerated and not again.rebuilt
    changed = ensure_built(Config.model_validate({"pilot": {"blend_band_deg": 3.0}}), layout)
    assert changed.regenerated and changed.rebuilt


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")
def test_compiler_is_selectable_and_a_missing_one_is_a_user_error(tmp_path) -> None:
    pipe = ensure_built(Config(), Layout(tmp_path / "gcc"), cc="gcc")
    assert pipe.built.info["cc"] == "gcc"
    with pytest.raises(UserError, match="compiler 'no-such-cc' not found"):
        ensure_built(Config(), Layout(tmp_path / "x"), cc="no-such-cc")


def test_a_changed_can_layout_file_regenerates(tmp_path) -> None:
    """The config only names the layout file: its content must count for staleness too."""
    import subprocess
    import sys

    subprocess.run([sys.executable, "-m", "sewt.host.cli", "dbc", "export", "daq.dbc"],
                   cwd=tmp_path, check=True, capture_output=True)
    subprocess.run([sys.executable, "-m", "sewt.host.cli", "dbc", "import", "daq.dbc",
                    "--out", "."], cwd=tmp_path, check=True, capture_output=True)
    layout_file = tmp_path / "can_layout.json"
    cfg = Config.model_validate({"daq": {"can_layout": str(layout_file)}})
    layout = Layout(tmp_path / "build")
    assert ensure_built(cfg, layout).regenerated
    assert not ensure_built(cfg, layout).regenerated
    layout_file.write_text(layout_file.read_text().replace('"frame_id": 256', '"frame_id": 288'))
    again = ensure_built(cfg, layout)
    assert again.regenerated and again.rebuilt
    assert "0x120" in (layout.gen / "sewt_can_daq.h").read_text().lower() or "288" in (
        layout.gen / "sewt_can_daq.h").read_text()


def test_a_library_built_with_extra_flags_is_stale(tmp_path) -> None:
    from sewt.codegen.build import build_library

    layout = Layout(tmp_path)
    ensure_built(Config(), layout)
    fused = build_library(layout.gen, layout.lib, extra_cflags=["-ffp-contract=fast"])
    assert fused.info["extra_cflags"] == ["-ffp-contract=fast"]
    again = ensure_built(Config(), layout)
    assert again.rebuilt and again.built.info["extra_cflags"] == []
    assert not ensure_built(Config(), layout).rebuilt


def _wrapper_cc(where, version: str):
    """A compiler that reports `version` and compiles with the real cc."""
    import os

    where.mkdir(parents=True, exist_ok=True)
    (where / "version.txt").write_text(version)
    cc = where / "cc"
    cc.write_text('#!/bin/sh\nif [ "$1" = "--version" ]; then cat "$(dirname "$0")/version.txt";'
                  ' exit 0; fi\nexec cc "$@"\n')
    os.chmod(cc, 0o755)
    return cc


def test_another_compiler_version_is_stale_and_the_record_says_what_ran(tmp_path) -> None:
    cc = _wrapper_cc(tmp_path / "bin", "wrapcc 1.0\nTarget: x86_64-linux-gnu\n")
    layout = Layout(tmp_path / "build")
    first = ensure_built(Config(), layout, cc=str(cc))
    assert first.rebuilt
    info = first.built.info
    assert info["cc_version_output"] == "wrapcc 1.0\nTarget: x86_64-linux-gnu"
    assert info["cc_version"] == "wrapcc 1.0"
    compiles = [c for c in info["commands"] if "-c" in c]
    assert len(compiles) == len(list(layout.gen.glob("*.c")))
    for cmd in compiles:
        assert cmd[0] == str(cc) and cmd[1: 1 + len(PINNED_CFLAGS)] == PINNED_CFLAGS
    assert info["commands"][-1][:3] == [str(cc), "-shared", "-o"]
    assert not ensure_built(Config(), layout, cc=str(cc)).rebuilt
    # the same name, another build of the compiler (only a later line differs): stale
    (tmp_path / "bin" / "version.txt").write_text("wrapcc 1.0\nTarget: aarch64-linux-gnu\n")
    assert ensure_built(Config(), layout, cc=str(cc)).rebuilt


def test_build_json_is_replaced_not_rewritten_in_place(tmp_path) -> None:
    """A reader holding the old build.json (here: a hard link to it) never sees it change
    under it: the new record is written beside it and renamed over it."""
    import os

    layout = Layout(tmp_path)
    ensure_built(Config(), layout)
    record = layout.lib / "build.json"
    old = record.read_text()
    os.link(record, tmp_path / "held.json")
    ensure_built(Config.model_validate({"pilot": {"blend_band_deg": 3.0}}), layout)
    assert record.read_text() != old
    assert (tmp_path / "held.json").read_text() == old
    assert sorted(p.name for p in layout.lib.iterdir()) == ["build.json", "libsewt.so", "obj"]


def _hanging_cc(where):
    """Answers --version, then hangs in a child process (as cc1 would) on any compile."""
    import os

    where.mkdir(parents=True, exist_ok=True)
    cc = where / "cc"
    cc.write_text('#!/bin/sh\nif [ "$1" = "--version" ]; then echo "hangcc 1"; exit 0; fi\n'
                  f'sleep 600 &\necho $! >> {where}/children\nwait\n')
    os.chmod(cc, 0o755)
    return cc


@pytest.mark.parametrize("what", ["library", "runner", "target"])
def test_a_hung_compiler_is_stopped_with_one_line(tmp_path, monkeypatch, default_layout,
                                                   default_lib, what) -> None:
    from sewt.codegen import toolchain
    from sewt.codegen.build import build_library, build_runner
    from sewt.codegen.build_target import build_target

    cc = _hanging_cc(tmp_path / "bin")
    monkeypatch.setattr(toolchain, "COMPILE_TIMEOUT_S", 1.0)
    build = {"library": lambda: build_library(default_layout.gen, tmp_path / "lib", str(cc)),
             "runner": lambda: build_runner(default_layout.gen, tmp_path / "run", str(cc)),
             "target": lambda: build_target(default_layout.gen, tmp_path / "tgt", str(cc))}
    with pytest.raises(UserError, match=r"compilation: '.*/cc' did not finish within 1 s"):
        build[what]()
    for pid in (tmp_path / "bin" / "children").read_text().split():
        assert _ends(int(pid)), pid  # its children were stopped too (they would sleep 600 s)


def _ends(pid: int) -> bool:
    """The process is gone or a zombie within a while: SIGKILL is sent, but a loaded
    machine takes its time to run the kill. A process not killed would live for 600 s."""
    import time
    from pathlib import Path

    end = time.monotonic() + 30.0
    while time.monotonic() < end:
        try:
            stat = Path(f"/proc/{pid}/stat").read_text()
        except FileNotFoundError:
            return True
        if stat.rsplit(")", 1)[1].split()[0] == "Z":
            return True
        time.sleep(0.05)
    return False


def test_a_hung_version_query_is_stopped(tmp_path, monkeypatch) -> None:
    import os

    from sewt.codegen import toolchain

    cc = tmp_path / "cc"
    cc.write_text("#!/bin/sh\nsleep 600\n")
    os.chmod(cc, 0o755)
    monkeypatch.setattr(toolchain, "VERSION_TIMEOUT_S", 0.5)
    with pytest.raises(UserError, match=r"asking .*cc for its version: .* within 0\.5 s"):
        ensure_built(Config(), Layout(tmp_path / "b"), cc=str(cc))


def test_an_unwritable_build_dir_is_one_line(tmp_path) -> None:
    import subprocess
    import sys

    afile = tmp_path / "afile"
    afile.write_text("x")
    res = subprocess.run([sys.executable, "-m", "sewt.host.cli", "build", "--build-dir",
                          str(afile / "sub")], capture_output=True, text=True)
    assert res.returncode == 2 and res.stderr.count("\n") == 1, res.stderr
    assert res.stderr.startswith(f"sewt build: {afile}"), res.stderr


def test_a_compile_error_is_the_line_that_says_what_is_wrong(tmp_path) -> None:
    from sewt.codegen import toolchain

    src = tmp_path / "bad.c"
    src.write_text("int f(void)\n{\n    return undeclared_thing;\n}\n")
    p = toolchain.plan("cc", [src], tmp_path / "obj", tmp_path / "bad")
    with pytest.raises(UserError) as err:
        toolchain.execute(p)
    message = str(err.value)
    assert "\n" not in message and message.startswith(f"{src}: compilation failed: ")
    assert "error:" in message and "undeclared_thing" in message
    assert not (tmp_path / "bad").exists()
