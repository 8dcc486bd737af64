"""tests/third_party.py takes only tests/files/dbc out of an sdist, and nothing outside it."""

from __future__ import annotations

import io
import tarfile
from pathlib import Path

import pytest
import third_party


def _sdist(path: Path, files: dict[str, bytes]) -> Path:
    with tarfile.open(path, "w:gz") as tar:
        for name, data in files.items():
            info = tarfile.TarInfo(name)
            info.size = len(data)
            tar.addfile(info, io.BytesIO(data))
    return path


def test_only_the_dbc_folder_is_extracted(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(third_party, "STORE", tmp_path / "store")
    sdist = _sdist(tmp_path / "cantools-9.9.tar.gz", {
        "cantools-9.9/setup.py": b"x",
        "cantools-9.9/tests/files/dbc/a.dbc": b"VERSION \"\"",
        "cantools-9.9/tests/files/dbc/sub/b.dbc": b"b",
        "cantools-9.9/tests/files/dbc/../../../../evil.dbc": b"evil",
        "cantools-9.9/tests/files/kcd/c.kcd": b"c",
    })
    dest = third_party._extract(sdist)
    assert dest == third_party.cantools_dbc_dir("9.9")
    got = sorted(p.relative_to(tmp_path / "store").as_posix()
                 for p in (tmp_path / "store").rglob("*") if p.is_file())
    assert got == ["cantools-9.9/tests/files/dbc/a.dbc", "cantools-9.9/tests/files/dbc/sub/b.dbc"]
    assert not list(tmp_path.rglob("evil.dbc"))


def test_an_sdist_without_dbc_files_is_an_error(tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(third_party, "STORE", tmp_path / "store")
    sdist = _sdist(tmp_path / "cantools-9.9.tar.gz", {"cantools-9.9/setup.py": b"x"})
    with pytest.raises(SystemExit, match="no tests/files/dbc in the sdist"):
        third_party._extract(sdist)
