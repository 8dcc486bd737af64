"""Outputs written after long work (a SIL run, a synthesis, a campaign) are whole or not at
all, and never lost: a path that was fine when the command line was checked but cannot be
written when the work is done (its folder became a file meanwhile) keeps the data in the
system's temporary folder, and the one-line error says where (issue 14).

Root ignores permission bits, so the failure is made with a path component that is a file
(ENOTDIR for everyone)."""

from __future__ import annotations

import re
import shutil
from pathlib import Path
from typing import IO

import pytest

from sewt import atomic
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import Layout
from sewt.errors import UserError
from sewt.host.cli import main

KEPT = re.compile(r"it is kept in (\S+?)(?:;|$)")


def _kept(message: str) -> list[Path]:
    paths = [Path(m) for m in KEPT.findall(message)]
    assert paths, message
    return paths


def test_write_kept_replaces_a_file_only_by_a_complete_one(tmp_path: Path) -> None:
    path = tmp_path / "sub" / "x.csv"  # missing folders are made
    assert atomic.write_kept(path, lambda fh: fh.write(b"one\n"), "trace") == path
    assert path.read_bytes() == b"one\n"

    def half(fh: IO[bytes]) -> None:
        fh.write(b"tw")
        raise RuntimeError("a bug half-way")

    with pytest.raises(RuntimeError):
        atomic.write_kept(path, half, "trace")
    assert path.read_bytes() == b"one\n"  # the old file, whole
    assert sorted(p.name for p in path.parent.iterdir()) == ["x.csv"]  # no temporary left


def test_a_folder_that_became_a_file_keeps_the_data_elsewhere(tmp_path: Path) -> None:
    (tmp_path / "d").write_text("not a folder\n")
    with pytest.raises(UserError) as exc:
        atomic.write_kept(tmp_path / "d" / "x.csv", lambda fh: fh.write(b"data\n"), "trace")
    msg = str(exc.value)
    assert msg.startswith(f"{tmp_path / 'd' / 'x.csv'}: cannot write the trace (")
    (kept,) = _kept(msg)
    try:
        assert kept.read_bytes() == b"data\n" and kept.suffix == ".csv"
    finally:
        kept.unlink()


def test_a_design_file_is_kept_when_its_path_went_away(tmp_path: Path) -> None:
    from sewt.codegen.design_file import load_design

    design = load_design("robust", 1e-3)
    (tmp_path / "d").write_text("")
    with pytest.raises(UserError) as exc:
        design.save(tmp_path / "d" / "robust.json")
    (kept,) = _kept(str(exc.value))
    try:
        assert kept.read_text(encoding="utf-8") == design.to_json()
    finally:
        kept.unlink()


def test_sil_after_the_run_keeps_trace_and_figures_and_says_where(
        default_layout: Layout, default_lib: ModelLibrary, tmp_path: Path,
        monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """`sewt sil 1 --trace out/t.csv --plots out/figs`: out/ is fine when the command line is
    checked, and replaced by a file while the SIL runs."""
    del default_lib  # built: the run is the SIL, not a compile
    from sewt.host.sil import session

    out = tmp_path / "out"
    out.mkdir()
    run = session.run

    def run_then_lose_the_folder(*args: object, **kwargs: object) -> session.SilResult:
        res = run(*args, **kwargs)  # type: ignore[arg-type]
        shutil.rmtree(out)
        out.write_text("a file where the folder was\n")
        return res

    monkeypatch.setattr(session, "run", run_then_lose_the_folder)
    rc = main(["sil", "1", "--build-dir", str(default_layout.root), "--trace",
               str(out / "t.csv"), "--plots", str(out / "figs")])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"sewt sil: {out / 'figs' / 'sil_scenario1_fig11.png'}: cannot write "
                          "the figure ("), err
    figure, trace = _kept(err.strip())
    try:
        assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        lines = trace.read_text(encoding="utf-8").splitlines()
        assert lines[0].startswith("time_s,stick_roll_rate_deg_s,")
        assert len(lines) > 1000  # every step of the run
    finally:
        figure.unlink()
        trace.unlink()
