"""The CLI's help and start-up (issue 14): every verb has a one-line description in
`sewt --help`, every option has help text, and the operator's one-shot verbs, `--help` and
`--version` import no numerical or plotting library (they cost seconds on a loaded machine).
"""

from __future__ import annotations

import argparse
import importlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

from sewt.host import cli

HEAVY = ("casadi", "scipy", "control", "matplotlib", "numpy", "pydantic", "asammdf", "pyxcp",
         "cantools", "jinja2", "dask", "pandas")


def test_every_verb_has_a_one_line_description_in_top_help(
        capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    for verb, what in cli.VERBS.items():
        assert what and "\n" not in what
        assert f"{verb} {' '.join(what.split())}" in text, verb


def _actions(p: argparse.ArgumentParser, name: str):
    for a in p._actions:
        if isinstance(a, argparse._SubParsersAction):
            for n, sp in a.choices.items():
                yield from _actions(sp, f"{name} {n}")
        elif not isinstance(a, argparse._HelpAction):
            yield name, a


@pytest.mark.parametrize("verb", list(cli.VERBS))
def test_every_option_has_help_text(verb: str) -> None:
    _, sub = cli._top()
    importlib.import_module(cli.module_of(verb)).register(sub)
    assert verb in sub.choices, f"{cli.module_of(verb)} does not register '{verb}'"
    missing = [f"{n}: {a.option_strings or a.dest}" for n, a in _actions(sub.choices[verb], verb)
               if not a.help]
    assert not missing


def test_stick_states_its_range_and_scenario_usage_reads_naturally(
        capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        cli.main(["stick", "--help"])
    assert "±15 °/s" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        cli.main(["scenario", "--help"])
    assert capsys.readouterr().out.startswith("usage: sewt scenario run {1,2,3,4} ")


PROBE = """
import json, sys
from sewt.host.cli import main
try:
    main(sys.argv[1:])
except SystemExit:
    pass
heavy = sorted({m.split('.')[0] for m in sys.modules} & set(json.loads({heavy!r})))
print(json.dumps(heavy), file=sys.__stderr__)
"""


@pytest.mark.parametrize("argv", [["--version"], ["--help"], ["status"], ["arm"],
                                  ["stick", "5"], ["get", "phi_rad"], ["get", "--list"],
                                  ["set", "k_rate_1_s", "1"], ["disarm"], ["status", "--help"]])
def test_one_shot_verbs_import_no_heavy_library(argv: list[str], tmp_path: Path) -> None:
    code = PROBE.replace("{heavy!r}", repr(json.dumps(HEAVY)))
    res = subprocess.run([sys.executable, "-c", code, *argv, *(
        ["--build-dir", str(tmp_path)] if argv[0] != "--version" and argv[0] != "--help" else [])],
        capture_output=True, text=True, timeout=300, check=False)
    heavy = json.loads(res.stderr.strip().splitlines()[-1])
    assert heavy == [], f"sewt {' '.join(argv)} imported {heavy}"


def test_progress_is_plain_lines_when_stderr_is_not_a_terminal(
        capsys: pytest.CaptureFixture[str]) -> None:
    from sewt.host.commands._common import Progress

    with Progress("sewt record", 10.0) as bar:
        for t in range(0, 101):
            bar.update(t / 10)
    lines = capsys.readouterr().err.splitlines()
    assert lines[0] == "sewt record …" and lines[-1].startswith("sewt record: done after ")
    assert lines[1:-1] == [f"sewt record: {p} % ({p // 10}/10 s)" for p in range(10, 100, 10)]


def test_every_command_module_is_reachable_from_the_verb_list() -> None:
    """A verb module added under host/commands/ but not to VERBS would never be imported."""
    folder = Path(cli.__file__).parent / "commands"
    modules = {p.stem for p in folder.glob("*.py") if not p.stem.startswith("_")}
    reachable = {cli.MODULES.get(v, v) for v in cli.VERBS}
    assert modules <= reachable, modules - reachable


def test_get_list_names_unit_bounds_and_writable(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """`sewt get --list` without a loaded target reads DIR/sewt-target.a2l."""
    from sewt.host.commands import operate
    from sewt.host.xcp_client import A2l, Signal

    a2l = A2l(signals={
        "k_rate_1_s": Signal("k_rate_1_s", "CHARACTERISTIC", 0, "FLOAT64_IEEE", "1/s", 0.0, 1e3),
        "cmd_stick_roll_rate_rad_s": Signal("cmd_stick_roll_rate_rad_s", "CHARACTERISTIC", 8,
                                            "FLOAT64_IEEE", "rad/s", -0.26, 0.26),
        "phi_rad": Signal("phi_rad", "MEASUREMENT", 16, "FLOAT64_IEEE", "rad", -1.8e308,
                          1.8e308)})
    (tmp_path / "sewt-target.a2l").write_text("/* stand-in */\n")
    monkeypatch.setattr(operate.XcpA2l, "load", staticmethod(lambda _path: a2l))
    assert cli.main(["get", "--list", "--build-dir", str(tmp_path)]) == 0
    rows = {line.split()[0]: line.split() for line in capsys.readouterr().out.splitlines()[2:]}
    assert rows["k_rate_1_s"] == ["k_rate_1_s", "parameter", "1/s", "0", "1000", "sewt", "set"]
    assert rows["cmd_stick_roll_rate_rad_s"][-2:] == ["by", "verb"]
    assert rows["phi_rad"] == ["phi_rad", "measurement", "rad", "-", "-", "no"]
