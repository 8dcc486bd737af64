"""Golden files: the generated code of the default setup, kept under tests/golden/default/.

Determinism is tested elsewhere; this shows *what* changed when a block, a design or a
template changes: the test fails with a unified diff. After an intended change, update
them with one line (from the repository root) and commit the diff:

    python tests/test_golden.py --update

Kept: every file `sewt generate` writes (the templates' glue, CasADi's C, the
interface code), the manifest without the hash of sewt's own Python sources (that changes
with any edit and says nothing about the output) and without the compiler name (taken
from $CC), and the bounds tables `sewt build` renders from the manifest (target_xcp/).
"""

from __future__ import annotations

import difflib
import json
import sys
import tempfile
from pathlib import Path

GOLDEN = Path(__file__).resolve().parent / "golden" / "default"
UPDATE = "python tests/test_golden.py --update"
MAX_DIFF_LINES = 400


def normalised_manifest(text: str) -> str:
    doc = json.loads(text)
    doc.pop("generator_sha256", None)
    doc.get("compiler", {}).pop("cc", None)
    return json.dumps(doc, indent=2, sort_keys=True) + "\n"


def render(gen_dir: Path, work: Path) -> dict[str, str]:
    """The golden set from a generated default tree (and its bounds tables)."""
    from sewt.codegen.generate import MANIFEST, read_manifest
    from sewt.codegen.xcp_bounds import render_host_cmd_bounds, render_xcp_bounds

    files = {p.relative_to(gen_dir).as_posix(): p.read_text(encoding="utf-8")
             for p in sorted(gen_dir.rglob("*")) if p.is_file()}
    files[MANIFEST] = normalised_manifest(files[MANIFEST])
    manifest = read_manifest(gen_dir) or {}
    for path in [*render_xcp_bounds(manifest, work), *render_host_cmd_bounds(manifest, work)]:
        files[f"target_xcp/{path.name}"] = path.read_text(encoding="utf-8")
    return files


def generate_default(out: Path) -> Path:
    from sewt.codegen.chain import build_definitions
    from sewt.codegen.config import Config
    from sewt.codegen.generate import generate

    return generate(build_definitions(Config()), out / "gen").out_dir


def stored() -> dict[str, str]:
    return {p.relative_to(GOLDEN).as_posix(): p.read_text(encoding="utf-8")
            for p in sorted(GOLDEN.rglob("*")) if p.is_file()}


def differences(golden: dict[str, str], actual: dict[str, str]) -> str:
    """A unified diff per changed file, and the files only one side has."""
    out: list[str] = []
    for name in sorted(golden.keys() | actual.keys()):
        if name not in actual:
            out.append(f"only in tests/golden/default: {name}")
        elif name not in golden:
            out.append(f"new generated file, not in tests/golden/default: {name}")
        elif golden[name] != actual[name]:
            out.extend(difflib.unified_diff(
                golden[name].splitlines(), actual[name].splitlines(),
                f"golden/default/{name}", f"generated/{name}", lineterm="", n=2))
    if len(out) > MAX_DIFF_LINES:
        out = [*out[:MAX_DIFF_LINES], f"... {len(out) - MAX_DIFF_LINES} more diff lines"]
    return "\n".join(out)


def update() -> int:
    import shutil

    with tempfile.TemporaryDirectory() as tmp:
        files = render(generate_default(Path(tmp)), Path(tmp) / "target_xcp")
    if GOLDEN.exists():
        shutil.rmtree(GOLDEN)  # only ever the golden folder itself
    for name, text in files.items():
        path = GOLDEN / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    print(f"wrote {len(files)} golden files to {GOLDEN}")
    return 0


def test_generated_code_of_the_default_setup_is_the_golden_code(default_lib, default_layout,
                                                                 tmp_path: Path) -> None:
    import pytest

    report = differences(stored(), render(default_layout.gen, tmp_path))
    if report:
        pytest.fail(f"generated code differs from tests/golden/default; if the change is "
                    f"intended, run `{UPDATE}` and commit the result:\n{report}", pytrace=False)


def test_a_change_shows_as_a_readable_diff() -> None:
    golden = {"a.c": "int a;\nint b;\n", "gone.h": "x\n"}
    actual = {"a.c": "int a;\nint c;\n", "new.h": "y\n"}
    lines = differences(golden, actual).splitlines()
    assert lines[:2] == ["--- golden/default/a.c", "+++ generated/a.c"]
    assert "-int b;" in lines and "+int c;" in lines
    assert "only in tests/golden/default: gone.h" in lines
    assert "new generated file, not in tests/golden/default: new.h" in lines
    assert differences(golden, dict(golden)) == ""


if __name__ == "__main__":
    if sys.argv[1:] != ["--update"]:
        sys.exit(f"usage: {UPDATE}")
    sys.exit(update())
