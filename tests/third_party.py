"""Third-party test inputs that are looked up, never copied into the repository.

cantools' own test DBCs (vehicle.dbc, abs.dbc, padding_bit_order.dbc, ...) are in its sdist
on PyPI, not in the wheel. `python3 tests/third_party.py` fetches the sdist of the
installed cantools (or, before the install, of the newest version the pyproject allows)
with pip into build/third_party/ (ignored) and extracts only `tests/files/dbc`; it does
nothing when that is already there. `.ci/run` runs it before the test command;
`cantools_dbc_dir()` is where the tests find the files.
"""

from __future__ import annotations

import importlib.metadata
import re
import subprocess
import sys
import tarfile
import tempfile
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STORE = ROOT / "build" / "third_party"
DBC_DIR = "tests/files/dbc"


def installed_cantools() -> str | None:
    try:
        return importlib.metadata.version("cantools")
    except importlib.metadata.PackageNotFoundError:
        return None


def cantools_dbc_dir(version: str | None = None) -> Path:
    """Where cantools' test DBCs of `version` (default: the installed one) are extracted."""
    return STORE / f"cantools-{version or installed_cantools()}" / DBC_DIR


def _requirement() -> str:
    """`cantools==<installed>`, else the pyproject's own cantools requirement."""
    version = installed_cantools()
    if version:
        return f"cantools=={version}"
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    return next(d for d in deps if re.match(r"cantools\b", d))


def _extract(sdist: Path) -> Path:
    """Only <top>/tests/files/dbc/* of the sdist, as regular files under STORE/<top>/."""
    with tarfile.open(sdist) as tar:
        members = tar.getmembers()
        top = members[0].name.split("/")[0]
        prefix = f"{top}/{DBC_DIR}/"
        dest = STORE / top / DBC_DIR
        dest.mkdir(parents=True, exist_ok=True)
        n = 0
        for m in members:
            rel = m.name.removeprefix(prefix)
            if not m.name.startswith(prefix) or not m.isfile() or ".." in Path(rel).parts:
                continue
            out = dest / rel
            out.parent.mkdir(parents=True, exist_ok=True)
            src = tar.extractfile(m)
            assert src is not None
            out.write_bytes(src.read())
            n += 1
    if n == 0:
        raise SystemExit(f"{sdist.name}: no {DBC_DIR} in the sdist")
    return dest


def fetch() -> Path:
    version = installed_cantools()
    if version and any(cantools_dbc_dir(version).glob("*.dbc")):
        return cantools_dbc_dir(version)
    with tempfile.TemporaryDirectory(prefix="sewt-sdist-") as tmp:
        subprocess.run([sys.executable, "-m", "pip", "download", "--quiet", "--no-deps",
                        "--no-binary", ":all:", "--dest", tmp, _requirement()], check=True)
        sdists = sorted(Path(tmp).glob("cantools-*.tar.gz"))
        if len(sdists) != 1:
            raise SystemExit(f"pip download {_requirement()}: expected one sdist, got "
                             f"{[p.name for p in Path(tmp).iterdir()]}")
        return _extract(sdists[0])


if __name__ == "__main__":
    where = fetch()
    print(f"cantools test DBCs: {where} ({len(list(where.glob('*.dbc')))} files)")
