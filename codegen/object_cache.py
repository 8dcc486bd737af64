"""Objects reused by content hash: a compile whose every input is unchanged is not run again.

The key of an object is the SHA-256 of everything that can change it: the compiler's whole
`--version` output, the exact command line (flags, paths, output name), the source's bytes
and the name and bytes of every header in the folders it can include from (its own and
each -I folder: more than it includes, never less). Any difference is another key, so the
build record's rule holds for each object: rebuilt on any difference. Build records are
unchanged (the exact commands, `cc --version`): a reused object is the object that command
produced from these very bytes.

The cache is a folder of `<key>.o` files: `$SEWT_OBJECT_CACHE`, else build/object-cache
(beside the default build root; `SEWT_OBJECT_CACHE=off` turns it off). Entries are written
beside and renamed in, so concurrent builds never see half an object; the oldest beyond
`MAX_ENTRIES` are removed after each build. Any failure of the cache is a cache miss.
The A2L of an executable is kept the same way (`<key>.a2l`, codegen/build_target.py): its
key is the executable's bytes, the manifest, sewt's generator sources and the endpoint.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
from collections.abc import Sequence
from pathlib import Path

from sewt.paths import DEFAULT_BUILD

ENV = "SEWT_OBJECT_CACHE"
MAX_ENTRIES = 512


def directory() -> Path | None:
    """The cache folder, or None when turned off."""
    value = os.environ.get(ENV)
    if value is not None and value.strip().lower() in ("", "off", "0", "none"):
        return None
    return Path(value) if value else DEFAULT_BUILD / "object-cache"


def key(identity: str, argv: Sequence[str], source: Path, include_dirs: Sequence[Path]) -> str:
    h = hashlib.sha256()
    for part in (identity, "\0".join(argv)):
        h.update(part.encode())
        h.update(b"\0")
    h.update(source.read_bytes())
    for folder in sorted(set(include_dirs)):
        for header in sorted(folder.glob("*.h")):
            h.update(f"\0{header}\0".encode())
            h.update(header.read_bytes())
    return h.hexdigest()


def fetch(cache: Path, key_: str, obj: Path, suffix: str = ".o") -> bool:
    """Copy the cached object to `obj`; False (nothing changed) when there is none."""
    entry = cache / f"{key_}{suffix}"
    partial = obj.with_name(f".{obj.name}.{os.getpid()}")
    try:
        shutil.copyfile(entry, partial)
        os.replace(partial, obj)
        os.utime(entry)  # recently used: pruned last
        return True
    except OSError:
        with contextlib.suppress(OSError):
            partial.unlink()
        return False


def store(cache: Path, key_: str, obj: Path, suffix: str = ".o") -> None:
    partial = cache / f".{key_}.{os.getpid()}"
    try:
        cache.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(obj, partial)
        os.replace(partial, cache / f"{key_}{suffix}")
    except OSError:
        with contextlib.suppress(OSError):
            partial.unlink()


def prune(cache: Path, keep: int = MAX_ENTRIES) -> None:
    """Remove the least recently used entries beyond `keep`."""
    try:
        entries = sorted([*cache.glob("*.o"), *cache.glob("*.a2l")],
                         key=lambda e: e.stat().st_mtime, reverse=True)
    except OSError:
        return
    for entry in entries[keep:]:
        with contextlib.suppress(OSError):
            entry.unlink()
