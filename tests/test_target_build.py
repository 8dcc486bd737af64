"""`sewt build` also produces DIR/sewt-target, with the pinned flags, rebuilt only when its
inputs change."""

from __future__ import annotations

import json
import re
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
    # the loop's exact percentiles are A2L measurements (target_c/rt_stats.h)
    a2l = (tmp_path / "sewt-target.a2l").read_text()
    for name in ("wake_latency_pct.p99_ns", "wake_latency_pct.p999_ns", "tet_pct.max_ns"):
        assert f"/begin MEASUREMENT {name} " in a2l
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


_ROW = re.compile(
    r'\{"(\w+)", \(uint32_t\)offsetof\(host_cmd_t, (\w+)\), (\S+), (\S+), (XCP_BOUND_\w+)\},')


def test_host_command_bounds_have_one_definition(tmp_path: Path) -> None:
    """The target's DOWNLOAD bounds (generated C) and the A2L limits the host reads are both
    codegen/host_commands.py, for a non-default configuration too."""
    from sewt.codegen.chain import build_definitions
    from sewt.codegen.config import DEG, Config
    from sewt.codegen.generate import generate
    from sewt.codegen.host_commands import host_commands
    from sewt.host.xcp_client import A2l

    cfg = Config.model_validate({"pilot": {"stick_rate_limit_deg_s": 10.0}})
    generate(build_definitions(cfg), tmp_path / "gen")
    exe = build_target(tmp_path / "gen", tmp_path, "cc")
    rows = _ROW.findall((tmp_path / "target_xcp" / "sewt_host_cmd_bounds.c").read_text())
    defined = host_commands(cfg.pilot)
    assert [(r[0], r[1]) for r in rows] == [(c.member, c.member) for c in defined]
    a2l = A2l.load(exe.with_suffix(".a2l"))
    for (_, _, lo, hi, kind), c in zip(rows, defined, strict=True):
        assert (float(lo), float(hi)) == (c.lo, c.hi), c.member
        assert (kind == "XCP_BOUND_SWITCH") == c.switch, c.member
        assert (a2l[c.a2l_name].lo, a2l[c.a2l_name].hi) == (c.lo, c.hi), c.member
    assert a2l["cmd_stick_roll_rate_rad_s"].hi == 10.0 * DEG


def test_a_command_member_without_a_bound_fails_the_build(tmp_path: Path) -> None:
    from sewt.codegen.generate import read_manifest
    from sewt.codegen.xcp_bounds import render_host_cmd_bounds
    from sewt.paths import TARGET_C

    gen = tmp_path / "gen"
    main(["generate", "--out", str(gen)])
    _, c_file = render_host_cmd_bounds(read_manifest(gen) or {}, tmp_path / "xcp")
    header = (TARGET_C / "host_link.h").read_text()
    grown = tmp_path / "grown"
    grown.mkdir()
    (grown / "host_link.h").write_text(
        header.replace("} host_cmd_t;", "    double reset_count;\n} host_cmd_t;"))
    argv = ["cc", "-std=c99", "-fsyntax-only", f"-I{tmp_path / 'xcp'}", f"-I{TARGET_C / 'xcp'}",
            str(c_file)]
    ok = subprocess.run([*argv, f"-I{TARGET_C}"], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    grown_res = subprocess.run([*argv[:2], f"-I{grown}", *argv[2:]], capture_output=True,
                               text=True)
    assert grown_res.returncode != 0 and "sewt_host_cmd_bounds_cover_all" in grown_res.stderr
