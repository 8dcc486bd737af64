"""The interface C is generated reproducibly: headed with its template, no timestamps, the
same bytes for the same definitions, and every file compiles with the pinned flags."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import jinja2
import pytest

from sewt.codegen.build import PINNED_CFLAGS
from sewt.codegen.chain import build_definitions
from sewt.codegen.config import Config
from sewt.codegen.generate import generate
from sewt.codegen.generate import template_environment as environment
from sewt.codegen.interfaces import render_interfaces
from sewt.codegen.interfaces.render import OUTPUTS


def test_rendering_is_reproducible_and_headed(tmp_path: Path) -> None:
    cfg = Config()
    defs = build_definitions(cfg)
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    paths = render_interfaces(defs, cfg, a)
    render_interfaces(defs, cfg, b)
    assert [p.name for p in paths] == [target for _, target in OUTPUTS]
    for (template, target), path in zip(OUTPUTS, paths, strict=True):
        text = path.read_text()
        assert text == (b / target).read_text()
        assert text.splitlines()[0] == f"/* generated from template {template} — do not edit */"
        assert not re.search(r"20\d\d-\d\d-\d\d|\d\d:\d\d:\d\d", text), target
        assert text.endswith("\n") and "\n\n\n" not in text


def test_generated_interface_files_compile_with_the_pinned_flags(tmp_path: Path) -> None:
    cfg = Config()
    gen = tmp_path / "gen"
    manifest = generate(build_definitions(cfg), gen).manifest
    for _, target in OUTPUTS:
        assert target in manifest["files"]  # rendered by `sewt generate`, listed with its hash
    for _, target in OUTPUTS:
        if target.endswith(".c"):
            subprocess.run(["cc", *PINNED_CFLAGS, f"-I{gen}", "-c", str(gen / target), "-o",
                            str(tmp_path / (target + ".o"))], check=True)


def test_templates_refuse_undefined_values() -> None:
    with pytest.raises(jinja2.UndefinedError):
        environment().get_template("pwm_channels.c.j2").render(template="x")
