"""Which XCP command handlers a corpus reaches: source-based coverage (llvm-cov).

Runs the coverage build of a fuzz target (fuzz/build.sh: BUILD/fuzz/cov/<target>) once over
every input of the corpus directories, merges the profile and reads, for every `case
XCP_CMD_...:` line of the slave's two dispatch switches (xcp_slave.c `dispatch`,
xcp_daq.c `xcp_daq_handle`), how often that case ran, and for every `cmd_*` function of the
two files how often it was entered. Prints the table, then `handlers reached: N/M`.
usage: python3 fuzz/coverage.py COV_BINARY CORPUS_DIR... [--require-all]
Exit 1 with --require-all if a handler was never reached, 2 if llvm is missing.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SOURCES = [ROOT / "target_c" / "xcp" / "xcp_slave.c", ROOT / "target_c" / "xcp" / "xcp_daq.c"]
CASE = re.compile(r"^\s*case XCP_CMD_(\w+):\s*(\w+)\(")
FUNC = re.compile(r"^static void (cmd_\w+)\(")


def tool(name: str) -> str:
    for candidate in (name, f"{name}-14"):
        if shutil.which(candidate):
            return candidate
    print(f"coverage: {name} not found (apt-get install llvm)", file=sys.stderr)
    raise SystemExit(2)


def profile(binary: Path, corpora: list[str], work: Path) -> dict:
    env = {**os.environ, "LLVM_PROFILE_FILE": str(work / "run-%p.profraw")}
    subprocess.run([str(binary), "-runs=0", *corpora], env=env, check=True, timeout=600,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    merged = work / "merged.profdata"
    subprocess.run([tool("llvm-profdata"), "merge", "-sparse", "-o", str(merged),
                    *map(str, work.glob("*.profraw"))], check=True, timeout=600)
    out = subprocess.run([tool("llvm-cov"), "export", "-format=text",
                          f"-instr-profile={merged}", str(binary)],
                         check=True, timeout=600, capture_output=True, text=True).stdout
    return json.loads(out)["data"][0]


def line_counts(file_data: dict) -> dict[int, int]:
    """Count of the first region that starts on each line."""
    counts: dict[int, int] = {}
    for line, _col, count, has_count, is_entry, is_gap in file_data["segments"]:
        if has_count and is_entry and not is_gap and line not in counts:
            counts[line] = count
    return counts


def table(data: dict) -> list[tuple[str, str, int]]:
    """(command, handler, executions) for every dispatch case, then every cmd_* function."""
    files = {Path(f["filename"]).resolve(): f for f in data["files"]}
    functions = {f["name"]: f["count"] for f in data["functions"]}
    rows: list[tuple[str, str, int]] = []
    defined: list[str] = []
    for src in SOURCES:
        counts = line_counts(files[src.resolve()])
        for i, text in enumerate(src.read_text().splitlines(), start=1):
            case = CASE.match(text)
            if case:
                rows.append((case.group(1), case.group(2), counts.get(i, 0)))
            func = FUNC.match(text)
            if func:
                defined.append(func.group(1))
    dispatched = {r[1] for r in rows}
    rows += [("-", f, functions.get(f, 0)) for f in defined if f not in dispatched]
    return rows


def main(argv: list[str]) -> int:
    require_all = "--require-all" in argv
    args = [a for a in argv if a != "--require-all"]
    binary, corpora = Path(args[0]), args[1:]
    with tempfile.TemporaryDirectory() as tmp:
        rows = table(profile(binary, corpora, Path(tmp)))
    print(f"{'command':<26}{'handler':<30}{'executions':>12}")
    for command, handler, count in rows:
        print(f"{command:<26}{handler:<30}{count:>12}{'' if count else '  NOT REACHED'}")
    reached = sum(1 for r in rows if r[2] > 0)
    print(f"handlers reached: {reached}/{len(rows)}")
    return 1 if require_all and reached < len(rows) else 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
