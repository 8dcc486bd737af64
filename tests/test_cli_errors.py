"""A battery of malformed inputs over every verb (issue 14): configs, design files, DBCs,
CLI values and unwritable output paths. Each must end in exit code 2 with exactly one line
on stderr and no traceback — and before any work: nothing is written into the output
paths. Every case the issue lists is here (marked "issue").

The cases run in-process through `sewt.host.cli.main` (a subprocess each would take
minutes on a loaded machine); an exception escaping `main` is the traceback the user would
have seen, and fails the case.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from sewt.host.cli import main
from sewt.paths import DESIGNS

# "@" in an argument is the battery's folder. In it: F is a regular file (so F/x cannot be
# created by anyone, root included), D an existing folder, c_NAME.toml the configs below,
# d_NAME.json the design files, b_NAME.dbc the DBCs.
CONFIGS: dict[str, str] = {
    "bank88": "[pilot]\nbank_limit_deg = 88\n",  # issue: the block's bound is 1.5 rad
    "jxx": "[roll_sim]\njxx_kgm2 = 1e308\n",  # issue
    "jxx_wt": "[control_interface]\njxx_wt_kgm2 = 1e300\n",  # issue
    "rcah_bool": "[pilot]\nrcah_limit_deg = true\n",  # issue: a boolean is not a number
    "unknown_key": "[pilot]\nbank_limt_deg = 50\n",
    "unknown_section": "[pilott]\nbank_limit_deg = 50\n",
    "daq_inline": "[daq]\nacc1 = { scale = 0 }\n",
    "daq_inline_key": "[daq]\nacc1 = { scale = 1, gain = 2 }\n",
    "daq_table": "[daq.acc2]\nscale = 1e10\n",
    "daq_raw": "[daq.acc3]\nscale = 0.1\nraw_min = 5\nraw_max = 5\n",
    "bad_toml": "[pilot\nx = 1\n",
    "string": "[timing]\nts_s = \"fast\"\n",
    "nan": "[reference]\nzeta = nan\n",
    "inf": "[reference]\nomega0_rad_s = inf\n",
    "negative": "[reference]\nzeta = -1\n",
    "huge_exponent": "[roll_sim]\njzz_kgm2 = 1e400\n",
    "ts": "[timing]\nts_s = 0.1\n",
    "order": "[pilot]\nrcah_limit_deg = 58\nblend_band_deg = 5\n",
    "inertia": "[roll_sim]\njxx_kgm2 = 1\njzz_kgm2 = 1\njzx_kgm2 = 2\n",
    "pwm_len": "[pwm]\nneutral_ns = [760000.0, 760000.0]\n",
    "pwm_dir": "[pwm]\ndirection = [1, 2, 1, 1]\n",
    "pwm_dir_bool": "[pwm]\ndirection = [1, true, 1, 1]\n",
    "pwm_freq": "[pwm]\nfrequency_hz = 0\n",
    "pwm_gain": "[pwm]\ngain_ns_per_rad = [509295.8, 509295.8, 509295.8, 2e9]\n",
    "pwm_slow": "[pwm]\nfrequency_hz = 1000\nmax_ns = [1120000.0, 1120000.0, 1120000.0, 1e6]\n",
    "flap_limit": "[inner_loop]\nflap_limit_deg = 45\n",
    "design_missing": "[inner_loop]\ndesign_file = \"no_such_design\"\n",
    "section_scalar": "pilot = 3\n",
    "int_for_list": "[pwm]\nmin_ns = 400000\n",
    "raw_float": "[daq.acc1]\nscale = 0.1\nraw_min = 1.5\n",
    "fade": "[engagement]\nfade_s = 0\n",
    "gains": "[error_controller]\nk_int_1_s3 = 1e6\n",
    "damping": "[roll_sim]\nroll_damping_nms_rad = 5\n",
    "layout_missing": "[daq]\ncan_layout = \"@/nonexistent_layout.json\"\n",
    "design_dir": "[inner_loop]\ndesign_file = \"@/D\"\n",
    "design_int": "[inner_loop]\ndesign_file = 5\n",
    "ts_mismatch": "timing = { ts_s = 0.002 }\n",
}
for _name in ("invalid_json", "format", "ts", "shape", "nan", "unstable_a", "unstable_loop",
              "matrix", "gla_inputs", "inputs", "list", "ragged"):
    CONFIGS[f"design_{_name}"] = f"[inner_loop]\ndesign_file = \"@/d_{_name}.json\"\n"

GENERATE = [["generate", "--config", f"@/c_{n}.toml", "--out", "@/gen"] for n in CONFIGS]
VERIFY = [["verify", "--config", f"@/c_{n}.toml", "--build-dir", "@/bd", "--steps", "1"]
          for n in ("bank88", "jxx", "jxx_wt", "rcah_bool", "daq_inline", "unknown_key",
                    "design_unstable_a", "nan")]
OTHER_CONFIG_VERBS = [
    ["build", "--config", "@/c_bank88.toml", "--build-dir", "@/bd"],
    ["build", "--config", "@/c_design_unstable_loop.toml", "--build-dir", "@/bd"],
    ["sil", "1", "--config", "@/c_jxx.toml", "--build-dir", "@/bd"],
    ["analyze", "--config", "@/c_daq_table.toml"],
    ["design", "--config", "@/c_ts.toml", "--out", "@/design.json"],
    ["dbc", "export", "--config", "@/c_daq_raw.toml", "@/out.dbc"],
    ["vwt", "--config", "@/c_bad_toml.toml", "--duration", "0.1"],
    ["generate", "--config", "@/nonexistent.toml", "--out", "@/gen"],
    ["generate", "--config", "@/D", "--out", "@/gen"],
    ["generate", "--config", "@/latin1.toml", "--out", "@/gen"],
]
CLI_VALUES = [
    ["demo", "--steps", "-5"],  # issue
    ["demo", "--steps", "many"],
    ["vwt", "--can", "notaport"],  # issue
    ["vwt", "--pwm-port", "99999"],  # issue
    ["vwt", "--gust-amp", "nan", "--gust-on"],  # issue
    ["vwt", "--gust-hz", "-5"],  # issue: refused as the control port refuses 'gust hz -5'
    ["vwt", "--duration", "-1"],  # issue
    ["vwt", "--duration", "nan"],
    ["vwt", "--control-port", "-1"],
    ["vwt", "--can", "127.0.0.1:0"],
    ["vwt", "--can", "no-such-host.invalid:20000"],
    ["vwt", "--gust-hz", "inf"],
    ["vwt", "--gust-amp", "-1"],
    ["vwt", "--pwm-failsafe-ms", "0"],
    ["vwt", "--wing", "@/nonexistent.toml", "--duration", "0.1"],
    ["verify", "--steps", "-1", "--build-dir", "@/bd"],
    ["verify", "--runner", "qemu-x", "--build-dir", "@/bd"],
    ["verify", "--cc", "gcc", "--runner", "no-such-runner-x", "--build-dir", "@/bd"],
    ["verify", "--lockstep", "--cc", "gcc", "--build-dir", "@/bd"],
    ["verify", "--real", "quad"],
    ["sil", "5"],
    ["sil", "one"],
    ["sil", "1", "--gust-hz", "0", "--build-dir", "@/bd"],
    ["scenario", "run", "3", "--gust-hz", "200", "--build-dir", "@/bd"],
    ["sil", "3", "--gust-amplitude", "9", "--build-dir", "@/bd"],
    ["sil", "1", "--wing", "@/nonexistent.toml", "--build-dir", "@/bd"],
    ["sil", "1", "--wing", "@/F", "--build-dir", "@/bd"],
    ["analyze", "--wing", "@/nonexistent.mat"],
    ["design", "--iterations", "0", "--out", "@/design.json"],
    ["design", "--method", "guess"],
    ["campaign", "@/nonexistent_spec.toml"],
    ["campaign", "@/F", "--workers", "0"],
    ["campaign", "@/F", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"],
    ["status", "--build-dir", "@/nobuild"],
    ["arm", "--build-dir", "@/nobuild"],
    ["disarm", "--build-dir", "@/nobuild"],
    ["ack", "--build-dir", "@/nobuild"],
    ["reset", "--build-dir", "@/nobuild"],
    ["ctrl", "maybe"],
    ["gla", "on", "--build-dir", "@/nobuild"],
    ["stick", "fast"],
    ["stick", "5", "--build-dir", "@/nobuild"],
    ["get", "--build-dir", "@/nobuild"],
    ["get", "phi_rad", "--build-dir", "@/nobuild"],
    ["get", "--list", "--build-dir", "@/nobuild"],
    ["set", "k_rate_1_s", "x"],
    ["set", "k_rate_1_s", "1", "--build-dir", "@/nobuild"],
    ["monitor", "--seconds", "x"],
    ["monitor", "--once", "--build-dir", "@/nobuild"],
    ["fly", "--build-dir", "@/nobuild"],
    ["record", "--seconds", "0", "--out", "@/r.mf4"],
    ["record", "--seconds", "-1", "--out", "@/r.mf4"],
    ["record", "--seconds", "1"],
    ["record", "--seconds", "1", "--out", "@/r.mf4", "--build-dir", "@/nobuild"],
    ["plot", "@/nonexistent.mf4"],
    ["plot", "@/F"],
    ["plot", "@/F", "--scenario", "9"],
    ["scenario", "run", "4"],
    ["scenario", "walk", "1"],
    ["scenario", "run", "1", "--build-dir", "@/nobuild"],
    ["load", "--xcp-port", "abc"],
    ["load", "--build-dir", "@/D"],
    ["load", "--stop", "--build-dir", "@/nobuild"],
    ["supervise", "--build-dir", "@/nobuild"],
    ["dbc"],
    ["dbc", "import", "@/nonexistent.dbc", "--out", "@/dbcout"],
    ["dbc", "import", "@/b_garbage.dbc", "--out", "@/dbcout"],
    ["dbc", "import", "@/b_empty.dbc", "--out", "@/dbcout"],
    ["dbc", "import", "@/b_garbage.dbc", "--map", "nomap", "--out", "@/dbcout"],
    ["dbc", "import", "@/b_garbage.dbc", "--bitrate", "fast"],
    ["bogus"],
    [],
    ["--bogus"],
]
FILES = [  # wing models, campaign specs, DBCs and other input files that are not what they say
    ["design", "--wing", "@/F.toml", "--out", "@/design.json"],
    ["design", "--wing", "@/F.npz", "--out", "@/design.json"],
    ["sil", "1", "--wing", "@/F.mat", "--build-dir", "@/bd"],
    ["analyze", "--wing", "@/F.npz"],
    ["campaign", "@/F.toml"],
    ["campaign", "@/spec_unknown.toml"],
    ["verify", "--cc", "no-such-cc-x", "--build-dir", "@/bd", "--steps", "1"],
    ["dbc", "import", "@/F.toml", "--bitrate", "-5", "--out", "@/dbcout"],
    ["dbc", "export", "--config", "@/c_layout_missing.toml", "@/out.dbc"],
    ["vwt", "--config", "@/c_layout_missing.toml", "--duration", "0.1"],
    ["sil", "1", "--gust-hz", "nan", "--build-dir", "@/bd"],
    ["generate", "--config", "@/bom.toml", "--out", "@/gen"],
    ["generate", "--out", "@/nonempty"],  # neither new, nor empty, nor a generation
]
UNWRITABLE = [
    ["generate", "--out", "@/F/x"],  # issue
    ["generate", "--out", "@/F"],
    ["build", "--build-dir", "@/F/x"],  # issue
    ["build", "--build-dir", "@/F"],
    ["verify", "--build-dir", "@/F/x"],
    ["sil", "1", "--trace", "@/F/x.csv"],  # issue
    ["sil", "1", "--trace", "@/D"],
    ["sil", "1", "--plots", "@/F/x"],  # issue
    ["sil", "1", "--plots", "@/F"],
    ["sil", "1", "--build-dir", "@/F/x"],
    ["plot", "@/F", "--out", "@/F/x"],  # issue
    ["record", "--seconds", "60", "--out", "@/F/sub/x.mf4"],  # issue
    ["record", "--seconds", "1", "--out", "@/D"],
    ["record", "--seconds", "1", "--out", "@/r.mf4", "--csv", "@/F/x.csv"],
    ["scenario", "run", "1", "--out", "@/F/x.mf4"],
    ["scenario", "run", "1", "--build-dir", "@/F"],
    ["design", "--out", "@/F/x.json"],
    ["design", "--out", "@/D"],
    ["dbc", "export", "@/F/x.dbc"],
    ["dbc", "export", "@/D"],
    ["dbc", "import", "@/b_garbage.dbc", "--out", "@/F"],
    ["campaign", "@/F", "--out", "@/F/x"],
    ["demo", "--plots", "@/F/x"],
    ["load", "--build-dir", "@/F/x"],
]
CASES = GENERATE + VERIFY + OTHER_CONFIG_VERBS + CLI_VALUES + FILES + UNWRITABLE


def _design_files(folder: Path) -> None:
    good = json.loads((DESIGNS / "robust_inner_loop.json").read_text())

    def write(name: str, doc: object) -> None:
        (folder / f"d_{name}.json").write_text(json.dumps(doc))

    (folder / "d_invalid_json.json").write_text('{"format": "sewt-inner-loop-design/1",\n')
    write("format", {**good, "format": "other/2"})
    write("ts", {**good, "ts_s": 0.002})
    write("shape", {**good, "b": good["b"][:-1]})
    (folder / "d_nan.json").write_text(json.dumps({**good, "a": [[float("nan")]]}))
    a = np.array(good["a"])
    write("unstable_a", {**good, "a": (a * 0 + np.eye(a.shape[0]) * 1.5).tolist()})
    # issue: C and D scaled by 1e4, closed-loop unstable with the design's own plant
    write("unstable_loop", {**good, "c": (np.array(good["c"]) * 1e4).tolist(),
                            "d": (np.array(good["d"]) * 1e4).tolist()})
    write("matrix", {**good, "a": "identity"})
    write("gla_inputs", {**good, "gla_inputs": ["mx_wt_nm"]})
    write("inputs", {**good, "inputs": ["a", "b"]})
    write("list", [])
    write("ragged", {**good, "a": [good["a"][0][:3], *good["a"][1:]]})


@pytest.fixture(scope="module")
def battery(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("battery")
    (folder / "F").write_text("a regular file\n")
    (folder / "D").mkdir()
    for name, text in CONFIGS.items():
        (folder / f"c_{name}.toml").write_text(text.replace("@", str(folder)))
    (folder / "latin1.toml").write_bytes("[pilot]\n# d\xe9j\xe0\n".encode("latin-1"))
    _design_files(folder)
    (folder / "b_garbage.dbc").write_text("this is not a DBC file\n{{{\n")
    (folder / "b_empty.dbc").write_text("")
    for suffix in ("toml", "npz", "mat"):
        (folder / f"F.{suffix}").write_text("garbage\n")
    (folder / "spec_unknown.toml").write_text("[bogus]\nx = 1\n")
    (folder / "bom.toml").write_bytes(b"\xef\xbb\xbf[pilot]\n")
    (folder / "nonempty").mkdir()
    (folder / "nonempty" / "notes.txt").write_text("mine\n")
    return folder


def _outputs(folder: Path) -> set[Path]:
    return set(folder.rglob("*"))


@pytest.mark.parametrize("argv", CASES, ids=[" ".join(c) or "<none>" for c in CASES])
def test_malformed_input_is_one_line_exit_2(battery: Path, argv: list[str],
                                            capsys: pytest.CaptureFixture[str],
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(battery / "D")  # a stray default output would land here, and be seen
    before = _outputs(battery)
    args = [a.replace("@", str(battery)) for a in argv]
    try:
        code = main(args)
    except SystemExit as exc:  # argparse
        code = exc.code
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert code == 2, f"exit {code}: {err}"
    assert len(lines) == 1 and lines[0].strip(), f"not one line on stderr: {err!r}"
    assert "Traceback" not in err
    assert _outputs(battery) == before, "something was written although the input was bad"


def test_the_battery_is_large_and_holds_every_case_of_the_issue() -> None:
    assert len(CASES) >= 100
    listed = [["demo", "--steps", "-5"], ["vwt", "--can", "notaport"],
              ["vwt", "--pwm-port", "99999"], ["vwt", "--gust-amp", "nan", "--gust-on"],
              ["vwt", "--gust-hz", "-5"], ["vwt", "--duration", "-1"]]
    assert all(c in CASES for c in listed)
    for verb in ("generate", "build", "sil", "plot", "record"):
        assert any(c[0] == verb and any("@/F/" in a for a in c) for c in UNWRITABLE)
    for name in ("bank88", "jxx", "jxx_wt", "rcah_bool", "design_unstable_loop"):
        assert ["generate", "--config", f"@/c_{name}.toml", "--out", "@/gen"] in CASES
    for name in ("bank88", "jxx", "jxx_wt"):
        assert any(c[0] == "verify" and f"@/c_{name}.toml" in c for c in CASES)


def _error(battery: Path, argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    try:
        main([a.replace("@", str(battery)) for a in argv])
    except SystemExit:
        pass
    return capsys.readouterr().err.strip()


def test_config_messages_name_the_line_key_value_and_the_whole_range(
        battery: Path, capsys: pytest.CaptureFixture[str]) -> None:
    gen = ["--out", "@/gen"]
    msg = _error(battery, ["generate", "--config", "@/c_bank88.toml", *gen], capsys)
    # the block's bound (1.5 rad) in the key's unit, with the config's own lower bound
    assert "c_bank88.toml:2: pilot.bank_limit_deg = 88: outside the allowed range " \
           "0 < value <= 85.943669 (pilot_command block: bank_limit_rad in [0, 1.5] rad)" in msg
    msg = _error(battery, ["generate", "--config", "@/c_unknown_key.toml", *gen], capsys)
    assert "did you mean 'bank_limit_deg'" in msg and "allowed [pilot]: rcah_limit_deg" in msg
    msg = _error(battery, ["generate", "--config", "@/c_daq_inline.toml", *gen], capsys)
    assert "c_daq_inline.toml:2: daq.acc1" in msg
    msg = _error(battery, ["generate", "--config", "@/c_daq_inline_key.toml", *gen], capsys)
    assert "c_daq_inline_key.toml:2: unknown key 'daq.acc1.gain'" in msg
    msg = _error(battery, ["generate", "--config", "@/c_daq_raw.toml", *gen], capsys)
    assert "c_daq_raw.toml:1: daq.acc3" in msg
    msg = _error(battery, ["generate", "--config", "@/c_rcah_bool.toml", *gen], capsys)
    assert "pilot.rcah_limit_deg = true: a boolean is not a number" in msg
    msg = _error(battery, ["generate", "--config", "@/c_negative.toml", *gen], capsys)
    assert msg.endswith("reference.zeta = -1: outside the allowed range 0.001 <= value <= 2")
    msg = _error(battery, ["generate", "--config", "@/c_design_unstable_loop.toml", *gen], capsys)
    assert "unstable" in msg and "--allow-unstable-design" in msg


def test_unwritable_record_fails_before_recording(battery: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    """The output is refused while parsing: no session is even looked for."""
    msg = _error(battery, ["record", "--seconds", "60", "--out", "@/F/sub/x.mf4",
                           "--build-dir", "@/nobuild"], capsys)
    assert "cannot write" in msg and "target.json" not in msg


def test_the_design_check_can_be_overridden(battery: Path) -> None:
    from sewt.host.commands._common import check_design

    class Args:
        allow_unstable_design = True

    from sewt.codegen.config import load_config

    cfg = load_config(battery / "c_design_unstable_loop.toml")
    check_design(Args(), cfg)  # no error: research use
    Args.allow_unstable_design = False
    from sewt.errors import UserError

    with pytest.raises(UserError, match="unstable"):
        check_design(Args(), cfg)


def test_a_closed_stdout_gives_no_traceback(tmp_path: Path) -> None:
    """`sewt build | head -1`: the reader goes away; no BrokenPipeError traceback."""
    import subprocess
    import sys

    for argv in (["--help"], ["--version"], ["status", "--help"]):
        read_end, write_end = os.pipe()
        os.close(read_end)  # every write now fails with EPIPE
        res = subprocess.run([sys.executable, "-m", "sewt.host.cli", *argv], stdout=write_end,
                             stderr=subprocess.PIPE, text=True, check=False, timeout=120)
        os.close(write_end)
        assert "Traceback" not in res.stderr and "BrokenPipe" not in res.stderr, res.stderr
