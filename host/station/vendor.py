"""The station's one third-party file set: uPlot (MIT, Leon Sorokin), vendored from the npm
registry so the page needs no CDN (the tunnel network has no internet). Pinned here by
version and SHA-256; `python -m sewt.host.station.vendor` fetches the pinned version again
(`npm pack`, needs npm and the registry) into host/station/static/ and checks the hashes;
`--check` only checks the files in place (tests/test_station_vendor.py does that)."""

from __future__ import annotations

import argparse
import hashlib
import shutil
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

UPLOT_VERSION = "1.6.32"
# file in the package → (vendored name, SHA-256)
FILES = {
    "package/dist/uPlot.iife.min.js": (
        "uPlot.iife.min.js", "19c8d4c6ad88929a79f4ae49d6f7161566dfd0ba3d15cc495e974f787eb78f1f"),
    "package/dist/uPlot.min.css": (
        "uPlot.min.css", "df630c6a8d6f8eeaff264b50f73ce5b114f646ffd9a0bb74f049b0a00135fa04"),
    "package/LICENSE": (
        "uPlot.LICENSE", "8f989229699b4fe2f1a0432d0e9edc338a8a911e250e2d1b01ecd770a5f5b1bd"),
}
TARBALL_SHA256 = "4b8a8191e425658e3ea8c8c1314b0fc679c861ee3a1af2b20c7b16ba50b5133d"
STATIC = Path(__file__).parent / "static"


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def check(folder: Path = STATIC) -> list[str]:
    """Files whose hash is not the pinned one (empty: all as pinned)."""
    return [name for name, digest in FILES.values()
            if not (folder / name).is_file() or sha256(folder / name) != digest]


def fetch(folder: Path = STATIC) -> None:
    """`npm pack uplot@VERSION`, the tarball's hash checked, the files copied in."""
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(["npm", "pack", f"uplot@{UPLOT_VERSION}", "--silent"], cwd=tmp,
                       check=True, stdout=subprocess.DEVNULL)
        tgz = Path(tmp) / f"uplot-{UPLOT_VERSION}.tgz"
        if sha256(tgz) != TARBALL_SHA256:
            raise SystemExit(f"{tgz.name}: SHA-256 {sha256(tgz)} is not the pinned "
                             f"{TARBALL_SHA256}")
        with tarfile.open(tgz) as tar:
            tar.extractall(tmp, members=[tar.getmember(m) for m in FILES], filter="data")
        for member, (name, _) in FILES.items():
            shutil.copyfile(Path(tmp) / member, folder / name)
    bad = check(folder)
    if bad:
        raise SystemExit(f"not the pinned content: {', '.join(bad)}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sewt.host.station.vendor",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="only check the vendored files")
    args = ap.parse_args(argv)
    if not args.check:
        fetch()
    bad = check()
    print(f"uPlot {UPLOT_VERSION}: " + (f"MISMATCH {', '.join(bad)}" if bad else "as pinned"))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
