"""`sewt build` also produces DIR/sewt-target, with the pinned flags, rebuilt only when its
inputs change."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from sewt.codegen.build import PINNED_CFLAGS
from sewt.codegen.build_target import build_target
from sewt.host.cli import main


def test_sewt_build_produces_the_target(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["build", "--build-dir", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    exe = tmp_path / "sewt-target"
    assert f"built: {exe} (CAN bus load 63 % at 1000000 bit/s)" in out
    info = json.loads((tmp_path / "sewt-target.json").read_text())
    assert info["cflags"][: len(PINNED_CFLAGS)] == PINNED_CFLAGS
    assert "-ffp-contract=off" in info["cflags"]
    help_text = subprocess.run([str(exe), "--help"], capture_output=True, text=True,
                               check=True).stdout
    assert help_text.startswith("usage: sewt-target")
    # unchanged inputs: not relinked; a changed runtime source: rebuilt
    stamp = exe.stat().st_mtime_ns
    assert build_target(tmp_path / "gen", tmp_path, "cc") == exe
    assert exe.stat().st_mtime_ns == stamp
    (tmp_path / "gen" / "sewt_pwm_channels.c").write_text(
        (tmp_path / "gen" / "sewt_pwm_channels.c").read_text() + "\n/* touched */\n")
    build_target(tmp_path / "gen", tmp_path, "cc")
    assert exe.stat().st_mtime_ns != stamp


def test_missing_generated_code_is_a_user_error(tmp_path: Path) -> None:
    from sewt.errors import UserError

    with pytest.raises(UserError, match=r"sewt_model.*missing.*sewt generate"):
        build_target(tmp_path, tmp_path, "cc")
