"""The one C compile pipeline: sewt's pinned flags and every compiler invocation.

The flags are the bit-exactness contract: C99, -O2, no contraction into fused multiply-add
(-ffp-contract=off; GCC contracts by default on aarch64), no fast-math. Every build (the
host library, `sewt-target`, the cross runner, the XCP test programs) is a `Plan` run by
`execute`: the same flags, the same timeouts, the same link-beside-then-rename.

A build record holds the exact command lines and the compiler's whole `--version` output:
a build is current only if the record matches what would be run now, with the same
compiler, on the same file contents. Extra flags, another compiler, a changed input:
stale.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
import signal
import subprocess
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sewt.codegen import object_cache
from sewt.errors import UserError

PINNED_CFLAGS = [
    "-std=c99",
    "-O2",
    "-ffp-contract=off",
    "-fno-fast-math",
    "-Wall",
    "-Wextra",
    "-Werror",
]
# CasADi's generated math keeps a fixed signature (iw, mem) whether it uses them or not.
CASADI_EXTRA = ["-Wno-unused-parameter"]
# POSIX.1-2008 for clock_nanosleep and friends.
POSIX_FLAGS = ["-D_POSIX_C_SOURCE=200809L"]
# Non-PIE so symbol values are the run-time addresses XCP uses; -g so the A2L generator can
# check the layout in DWARF. Neither changes the arithmetic.
NOPIE_CFLAGS = ["-g", "-fno-pie"]
NOPIE_LDFLAGS = ["-no-pie"]

# Generous: a hung compiler (or an emulated one) must end in an error, not a stuck build.
COMPILE_TIMEOUT_S = 600.0
VERSION_TIMEOUT_S = 30.0


def default_cc() -> str:
    return os.environ.get("CC", "cc")


def run_tool(argv: Sequence[str], what: str, timeout_s: float) -> str:
    """Run `argv`, return its stdout. A tool that cannot start, fails or outlives
    `timeout_s` (its whole process group is killed) is one UserError line."""
    try:
        proc = subprocess.Popen(list(argv), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, start_new_session=True)
    except OSError as exc:
        raise UserError(f"{what}: cannot run '{argv[0]}' ({exc.strerror or exc})") from None
    with proc:
        try:
            out, err = proc.communicate(timeout=timeout_s)
        except BaseException as exc:  # the timeout, or ^C (which its own session never sees)
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)  # cc's own children (cc1, as, ld) too
            proc.communicate()
            if isinstance(exc, subprocess.TimeoutExpired):
                raise UserError(f"{what}: '{argv[0]}' did not finish within {timeout_s:g} s "
                                "(stopped)") from None
            raise
    if proc.returncode != 0:
        raise UserError(f"{what} failed: {_first_error(err, proc.returncode)}")
    return out


def _first_error(stderr: str, returncode: int) -> str:
    """The line that says what went wrong ("x.c:3:1: error: ..."), not "In function ..."."""
    lines = [ln.strip() for ln in stderr.splitlines() if ln.strip()]
    errors = [ln for ln in lines if "error:" in ln]
    return (errors or lines or [f"exit code {returncode}"])[0]


def compiler_identity(cc: str) -> str:
    """The whole `cc --version` output: version, target, configuration."""
    if shutil.which(cc) is None:
        raise UserError(f"compiler '{cc}' not found (set CC or install it)")
    out = run_tool([cc, "--version"], f"asking {cc} for its version", VERSION_TIMEOUT_S)
    return out.strip() or cc


def compiler_version(cc: str) -> str:
    """The first line of `cc --version` (what `sewt build` prints)."""
    return compiler_identity(cc).splitlines()[0]


def cflags_for(source: Path) -> list[str]:
    """The pinned flags, and the one warning CasADi's generated math needs off."""
    return PINNED_CFLAGS + (CASADI_EXTRA if source.stem.endswith("_casadi") else [])


@dataclass(frozen=True)
class Unit:
    source: Path
    obj: Path
    flags: tuple[str, ...]  # everything between the compiler and `-c`

    def argv(self, cc: str) -> list[str]:
        return [cc, *self.flags, "-c", str(self.source), "-o", str(self.obj)]


@dataclass(frozen=True)
class Plan:
    """Compile every unit, link them into `output`."""

    cc: str
    units: tuple[Unit, ...]
    link_flags: tuple[str, ...]
    output: Path
    libs: tuple[str, ...] = ("-lm",)

    def link_argv(self, out: Path) -> list[str]:
        return [self.cc, *self.link_flags, "-o", str(out), *(str(u.obj) for u in self.units),
                *self.libs]

    def commands(self) -> list[list[str]]:
        return [*(u.argv(self.cc) for u in self.units), self.link_argv(self.output)]


def plan(
    cc: str,
    sources: Iterable[Path],
    obj_dir: Path,
    output: Path,
    flags: Callable[[Path], Sequence[str]] = cflags_for,
    link_flags: Sequence[str] = (),
) -> Plan:
    """`flags(source)` gives each unit's flags (default: the pinned ones)."""
    units = tuple(Unit(s, obj_dir / f"{s.parent.name}_{s.stem}.o", tuple(flags(s)))
                  for s in sources)
    return Plan(cc, units, tuple(link_flags), output)


def execute(p: Plan) -> Path:
    """Compile in parallel, link beside the output, rename: a process that has the old
    file loaded or running keeps its mapping intact."""
    return execute_counted(p)[0]


def execute_counted(p: Plan) -> tuple[Path, int]:
    """`execute`, and how many objects came from the object cache instead of the compiler."""
    for unit in p.units:
        unit.obj.parent.mkdir(parents=True, exist_ok=True)
    cache = object_cache.directory()
    identity = compiler_identity(p.cc) if cache is not None else ""
    reused: list[Path] = []  # list.append is atomic across the pool's threads

    def one(unit: Unit) -> None:
        if cache is None:
            run_tool(unit.argv(p.cc), f"{unit.source}: compilation", COMPILE_TIMEOUT_S)
            return
        key = object_cache.key(identity, unit.argv(p.cc), unit.source, _include_dirs(unit))
        if object_cache.fetch(cache, key, unit.obj):
            reused.append(unit.obj)
            return
        run_tool(unit.argv(p.cc), f"{unit.source}: compilation", COMPILE_TIMEOUT_S)
        object_cache.store(cache, key, unit.obj)

    with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        jobs = [pool.submit(one, unit) for unit in p.units]
        try:
            for job in jobs:
                job.result()
        except BaseException:
            for job in jobs:
                job.cancel()  # the first error is the answer: start no more compiles
            raise
    partial = p.output.with_name(f".{p.output.name}.{os.getpid()}")
    try:
        run_tool(p.link_argv(partial), f"linking {p.output}", COMPILE_TIMEOUT_S)
        os.replace(partial, p.output)
    finally:
        partial.unlink(missing_ok=True)
    if cache is not None:
        object_cache.prune(cache)
    return p.output, len(reused)


def _include_dirs(unit: Unit) -> list[Path]:
    """Where the unit's quoted includes can come from: its own folder and its -I folders."""
    return [unit.source.parent, *(Path(f[2:]) for f in unit.flags if f.startswith("-I"))]


def inputs_sha256(p: Plan) -> str:
    """Hash of every file the plan reads: its sources and the headers beside them and in
    its -I folders."""
    dirs = {d for u in p.units for d in _include_dirs(u)}
    headers = sorted({h for d in dirs for h in d.glob("*.h")})
    h = hashlib.sha256()
    for path in [*(u.source for u in p.units), *headers]:
        h.update(str(path).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def build_record(p: Plan) -> dict[str, Any]:
    """What a build was made of, for `is_current` (stored as JSON beside the output)."""
    identity = compiler_identity(p.cc)
    return {
        "cc": p.cc,
        "cc_version": identity.splitlines()[0],
        "cc_version_output": identity,
        "commands": p.commands(),
        "inputs_sha256": inputs_sha256(p),
    }


def is_current(record: Mapping[str, Any], p: Plan) -> bool:
    """True only when `record` is exactly what building `p` now would record."""
    if not p.output.is_file() or record.get("commands") != p.commands():
        return False
    if record.get("inputs_sha256") != inputs_sha256(p):
        return False
    return record.get("cc_version_output") == compiler_identity(p.cc)
