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
