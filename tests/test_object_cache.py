"""Objects reused by content hash (codegen/object_cache.py): an unchanged compile is not
run again, any difference in what it reads or how it is run compiles anew."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from sewt.codegen import object_cache, toolchain


@pytest.fixture
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    folder = tmp_path / "cache"
    monkeypatch.setenv(object_cache.ENV, str(folder))
    return folder


def _sources(root: Path, value: str = "2.5") -> Path:
    src = root / "src"
    src.mkdir(parents=True, exist_ok=True)
    (src / "k.h").write_text(f"#define K {value}\n")
    (src / "a.c").write_text('#include "k.h"\ndouble a(double x) { return K * x; }\n')
    other = root / "other"  # another folder: none of src's headers can reach it
    other.mkdir(exist_ok=True)
    (other / "b.c").write_text("double b(double x) { return x + 1.0; }\n")
    return src


def _build(src: Path, out: Path, flags: tuple[str, ...] = ()) -> tuple[toolchain.Plan, int]:
    sources = [src / "a.c", src.parent / "other" / "b.c"]
    p = toolchain.plan("cc", sources, out / "obj", out / "lib.so",
                       lambda s: [*toolchain.cflags_for(s), *flags, "-fPIC"],
                       link_flags=["-shared"])
    return p, toolchain.execute_counted(p)[1]


def test_an_unchanged_compile_is_reused_bit_for_bit(cache: Path, tmp_path: Path) -> None:
    src = _sources(tmp_path)
    p1, first = _build(src, tmp_path / "one")
    objects = {u.obj.name: u.obj.read_bytes() for u in p1.units}
    for u in p1.units:
        u.obj.unlink()
    p2, second = _build(src, tmp_path / "one")
    assert (first, second) == (0, 2)
    assert {u.obj.name: u.obj.read_bytes() for u in p2.units} == objects
    assert len(list(cache.glob("*.o"))) == 2


def test_a_changed_header_or_flag_compiles_anew(cache: Path, tmp_path: Path) -> None:
    src = _sources(tmp_path)
    _build(src, tmp_path / "out")
    _sources(tmp_path, "2.5000000000000004")  # a.c's bytes unchanged, its header not
    p, reused = _build(src, tmp_path / "out")
    assert reused == 1  # b.c only: a header beside a.c changed
    assert b"\x01\x00\x00\x00\x00\x00\x04@" in next(u for u in p.units
                                                  if u.source.name == "a.c").obj.read_bytes()
    _, reused = _build(src, tmp_path / "out", ("-DEXTRA",))
    assert reused == 0


def test_another_compiler_identity_compiles_anew(cache: Path, tmp_path: Path,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    src = _sources(tmp_path)
    _build(src, tmp_path / "out")
    wrapper = tmp_path / "bin" / "cc"
    wrapper.parent.mkdir()
    real = os.popen("command -v cc").read().strip()
    wrapper.write_text("#!/bin/sh\n"
                       'if [ "$1" = --version ]; then echo "cc 99.0 (another build)"; exit 0; fi\n'
                       f'exec {real} "$@"\n')
    wrapper.chmod(wrapper.stat().st_mode | stat.S_IEXEC)
    monkeypatch.setenv("PATH", f"{wrapper.parent}:{os.environ['PATH']}")
    _, reused = _build(src, tmp_path / "out")
    assert reused == 0


def test_the_cache_can_be_turned_off(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(object_cache.ENV, "off")
    assert object_cache.directory() is None
    src = _sources(tmp_path)
    _build(src, tmp_path / "out")
    _, reused = _build(src, tmp_path / "out")
    assert reused == 0


def test_the_build_record_still_holds_the_exact_commands(cache: Path, tmp_path: Path) -> None:
    src = _sources(tmp_path)
    p, _ = _build(src, tmp_path / "out")
    record = toolchain.build_record(p)
    _, reused = _build(src, tmp_path / "out")
    assert reused == 2
    assert toolchain.is_current(record, p)
    assert record["commands"] == p.commands()


def test_pruning_keeps_the_most_recent_entries(tmp_path: Path) -> None:
    folder = tmp_path / "c"
    folder.mkdir()
    for i in range(5):
        entry = folder / f"{i:02d}.o"
        entry.write_bytes(b"x")
        os.utime(entry, (1000 + i, 1000 + i))
    object_cache.prune(folder, keep=2)
    assert sorted(e.name for e in folder.glob("*.o")) == ["03.o", "04.o"]
