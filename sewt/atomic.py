"""Files that are either the old version or the complete new one, never half written.

Write a temporary file beside the target (same directory, so same file system), then
rename it over the target: a crash, a full disk or a reader at the wrong moment sees the
old file or the new one.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from sewt.errors import UserError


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


def write_kept(path: Path, write: Callable[[IO[bytes]], None], what: str) -> Path:
    """`write(fh)` into a temporary file beside `path`, renamed to `path` when complete (an
    existing file is replaced only by a complete one; missing folders are made). For data
    that took long work to make (a SIL run, a synthesis, a campaign): if the file cannot be
    written there after all (the folder went away or became a file meanwhile, a full disk),
    the data is not lost: a complete temporary stays where it is, else `write` runs again
    into the system's temporary folder, and the UserError names the file that holds it."""
    tmp = temporary_beside(path, path.suffix)
    complete = False
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(tmp, "xb") as fh:
            write(fh)
        complete = True
        os.replace(tmp, path)
        return path
    except OSError as exc:
        why = exc.strerror or str(exc)
        if complete:
            raise UserError(f"{path}: cannot write the {what} ({why}); it is kept in {tmp}"
                            ) from None
        _remove(tmp)
    except BaseException:
        _remove(tmp)
        raise
    import tempfile

    fd, name = tempfile.mkstemp(prefix=f"sewt-{path.stem}-", suffix=path.suffix)
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
    except OSError as again:
        _remove(Path(name))
        raise UserError(f"{path}: cannot write the {what} ({why}), nor keep it in "
                        f"{Path(name).parent} ({again.strerror or again})") from None
    raise UserError(f"{path}: cannot write the {what} ({why}); it is kept in {name}")


def _remove(path: Path) -> None:
    try:
        path.unlink(missing_ok=True)
    except OSError:
        pass
