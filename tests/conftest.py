"""Shared fixtures: one generated + built default setup per test session."""

from __future__ import annotations

from pathlib import Path

import pytest

from sewt.codegen.config import Config
from sewt.codegen.library import ModelLibrary
from sewt.codegen.pipeline import Layout


@pytest.fixture(scope="session")
def default_layout(tmp_path_factory: pytest.TempPathFactory) -> Layout:
    return Layout(tmp_path_factory.mktemp("build"))


@pytest.fixture(scope="session")
def default_lib(default_layout: Layout) -> ModelLibrary:
    return ModelLibrary.ensure(Config(), default_layout)


@pytest.fixture
def write_toml(tmp_path: Path):
    def write(text: str, name: str = "cfg.toml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path

    return write
