"""Mutation check of the proof: apply each mutant (tests/mutation/mutants.toml, a patch in
patches/) to a scratch copy of the tree under build/mutation/, run its checks there, and
report which check killed it and the kill rate over the non-equivalent mutants.

    python tests/mutation/run.py            # every mutant (tens of minutes on 2 cores)
    python tests/mutation/run.py --short    # the CI subset, shorter runs (a few minutes)
    python tests/mutation/run.py --only daq-integer-mean --keep

The scratch copy imports as `sewt` through PYTHONPATH (its `sewt/` gets links to codegen/,
host/, templates/, target_c/, the installed layout), ahead of the editable install, so the
CLI, the tests and the `sewt-udp` CAN interface all run the mutated code.
Exit 0 when every non-equivalent mutant is killed and every equivalent one survives.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
IGNORED = shutil.ignore_patterns("build", ".git", "__pycache__", "*.egg-info", ".pytest_cache",
                                 ".ruff_cache", ".hypothesis")
PACKAGES = ["codegen", "host", "templates", "target_c"]


@dataclass
class Mutant:
    name: str
    stage: str
    what: str
    checks: list[str]
    short: bool = False
    survivor: bool = False
    equivalent: str = ""
    patch: str = ""  # default: the mutant's name


@dataclass
class Outcome:
    mutant: Mutant
    killed_by: str = ""  # the check that failed; empty: survived
    evidence: str = ""  # its result line
    error: str = ""  # the mutant could not be tried (patch does not apply)
    seconds: float = 0.0
    ran: list[str] = field(default_factory=list)


def load_mutants(path: Path = HERE / "mutants.toml") -> list[Mutant]:
    return [Mutant(**m) for m in tomllib.loads(path.read_text())["mutant"]]


def scratch_copy(m: Mutant, base: Path) -> Path:
    """base/NAME/src: the tree with the patch applied, importable as `sewt` from there."""
    where = base / m.name
    if where.exists():
        shutil.rmtree(where)
    src = where / "src"
    shutil.copytree(ROOT, src, ignore=IGNORED)
    patch = HERE / "patches" / f"{m.patch or m.name}.patch"
    res = subprocess.run(["git", "apply", "--verbose", str(patch)], cwd=src,
                         capture_output=True, text=True)
    if res.returncode != 0:
        raise RuntimeError(f"{patch.name} does not apply: {res.stderr.strip()[-300:]}")
    for name in PACKAGES:  # the installed layout: sewt.codegen is codegen/, ...
        (src / "sewt" / name).symlink_to(Path("..") / name)
    return where


def check_command(check: str, steps: int, verify_steps: int) -> list[str]:
    cli = [sys.executable, "-m", "sewt.host.cli", "verify", "--quiet"]
    if check == "verify":
        return [*cli, "--steps", str(verify_steps), "--build-dir", "build"]
    if check == "lockstep":
        return [*cli, "--lockstep", "--steps", str(steps), "--build-dir", "build"]
    if check == "lockstep-distinct":
        return [*cli, "--lockstep", "--steps", str(steps), "--build-dir", "build-distinct",
                "--config", "tests/mutation/distinct_flaps.toml"]
    if check.startswith("pytest:"):
        return [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider",
                check.split(":", 1)[1]]
    raise ValueError(f"unknown check {check!r}")


def last_line(text: str) -> str:
    lines = [ln for ln in text.strip().splitlines() if ln.strip()]
    return lines[-1][:300] if lines else ""


def try_mutant(m: Mutant, base: Path, steps: int, verify_steps: int, keep: bool) -> Outcome:
    out = Outcome(m)
    start = time.monotonic()
    try:
        where = scratch_copy(m, base)
    except RuntimeError as exc:
        out.error = str(exc)
        return out
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(where / "src"), *filter(None, [os.environ.get("PYTHONPATH")])])}
    try:
        for check in m.checks:
            out.ran.append(check)
            res = subprocess.run(check_command(check, steps, verify_steps), cwd=where / "src",
                                 env=env, capture_output=True, text=True, timeout=1800)
            if res.returncode != 0:
                out.killed_by = check
                out.evidence = last_line(res.stdout) or last_line(res.stderr)
                break
    finally:
        out.seconds = time.monotonic() - start
        if not keep:
            shutil.rmtree(where, ignore_errors=True)
    return out


def status(o: Outcome) -> str:
    if o.error:
        return f"ERROR ({o.error})"
    if o.mutant.equivalent:
        return ("equivalent, survived as expected" if not o.killed_by
                else f"claimed equivalent but KILLED by {o.killed_by}")
    return f"killed by {o.killed_by}" if o.killed_by else "SURVIVED"


def report(outcomes: list[Outcome]) -> tuple[str, bool]:
    rows = [f"{'mutant':32} {'stage':48} {'s':>5}  result"]
    for o in outcomes:
        tag = " (issue-17 survivor)" if o.mutant.survivor else ""
        rows.append(f"{o.mutant.name:32} {o.mutant.stage[:48]:48} {o.seconds:5.0f}  "
                    f"{status(o)}{tag}")
        if o.killed_by and o.evidence:
            rows.append(f"{'':32}   {o.evidence}")
    counted = [o for o in outcomes if not o.mutant.equivalent]
    killed = sum(bool(o.killed_by) for o in counted)
    rate = 100.0 * killed / len(counted) if counted else 100.0
    rows.append(f"kill rate: {killed}/{len(counted)} non-equivalent mutants killed ({rate:.0f} %)")
    for o in outcomes:
        if o.mutant.equivalent:
            rows.append(f"equivalent: {o.mutant.name}: {o.mutant.equivalent}")
    ok = (killed == len(counted) and not any(o.error for o in outcomes)
          and not any(o.killed_by for o in outcomes if o.mutant.equivalent))
    return "\n".join(rows), ok


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--short", action="store_true",
                    help="only the CI subset (short = true), with shorter runs")
    ap.add_argument("--only", nargs="+", metavar="NAME", help="only these mutants")
    ap.add_argument("--steps", type=int, help="lockstep steps per run (default 1500; short 600)")
    ap.add_argument("--keep", action="store_true", help="keep the scratch copies")
    ap.add_argument("--scratch", type=Path, default=ROOT / "build" / "mutation")
    args = ap.parse_args(argv)
    mutants = load_mutants()
    if args.only:
        unknown = set(args.only) - {m.name for m in mutants}
        if unknown:
            ap.error(f"unknown mutants: {', '.join(sorted(unknown))}")
        mutants = [m for m in mutants if m.name in args.only]
    elif args.short:
        mutants = [m for m in mutants if m.short]
    steps = args.steps or (600 if args.short else 1500)
    verify_steps = 500 if args.short else 2000
    outcomes = []
    for m in mutants:
        o = try_mutant(m, args.scratch, steps, verify_steps, args.keep)
        print(f"{m.name}: {status(o)} ({o.seconds:.0f} s)", file=sys.stderr, flush=True)
        outcomes.append(o)
    text, ok = report(outcomes)
    print(text)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
