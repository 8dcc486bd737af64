"""Files that are either the old version or the complete new one, never half written.

Write a temporary file beside the target (same directory, so same file system), then
rename it over the target: a crash, a full disk or a reader at the wrong moment sees the
old file or the new one.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any


def temporary_beside(path: Path, suffix: str = "") -> Path:
    """A fresh name in `path`'s directory, hidden, naming the file it is for."""
    return path.with_name(f".{path.name}.{os.getpid()}-{os.urandom(4).hex()}.tmp{suffix}")


def write_bytes(path: Path, data: bytes, mode: int = 0o644) -> Path:
    """The temporary is created with its final permissions (a key file is never readable by
    others, not even for a moment) and synced before the rename."""
    tmp = temporary_beside(path)
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, mode)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def write_text(path: Path, text: str, encoding: str = "utf-8", mode: int = 0o644) -> Path:
    return write_bytes(path, text.encode(encoding), mode)


def write_json(path: Path, doc: Any) -> Path:
    return write_text(path, json.dumps(doc, indent=2) + "\n")
