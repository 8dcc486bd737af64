"""Packaging: every Python package in the tree is installed (pyproject lists them by hand,
because codegen/ and host/ install under the `sewt.` prefix)."""

from __future__ import annotations

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_every_package_directory_is_listed_in_pyproject() -> None:
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
                 ["packages"])
    found = {"sewt"}
    for top, prefix in (("codegen", "sewt.codegen"), ("host", "sewt.host")):
        for init in (ROOT / top).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT / top)
            found.add(".".join([prefix, *rel.parts]) if rel.parts else prefix)
    missing = found - listed
    assert not missing, f"add to [tool.setuptools] packages in pyproject.toml: {sorted(missing)}"
    stale = {p for p in listed - found if not p.startswith(("sewt.templates", "sewt.target_c"))}
    assert not stale, f"listed but not in the tree: {sorted(stale)}"
