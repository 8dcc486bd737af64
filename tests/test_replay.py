"""`sewt replay` over SIL recordings (`sewt sil N --record`): bit-exact, an edited bit is
caught with its step and signal, other definitions are refused; what the MDF4 and CSV
carry (units, comments, integer counters, parameter writes). The live recording's replay
is in tests/test_recording.py (it needs the loopback rig)."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from sewt.codegen.chain import build_definitions
from sewt.codegen.config import default_config
from sewt.host.cli import main
from sewt.host.recording import (
    COUNTER,
    DIMENSIONLESS,
    ParamTable,
    Recording,
    read_mf4,
    write_csv,
    write_mf4,
)
from sewt.host.replay import plan

SCENARIO = 3  # 14 s: the controller and GLA switch on part-way (enables change mid-run)
STEPS = 14_000


@pytest.fixture(scope="module")
def sil_rec(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("replay")
    rec = root / "s3.mf4"
    assert main(["sil", str(SCENARIO), "--json", "--record", str(rec),
                 "--build-dir", str(root / "build")]) == 0
    return rec, root / "build"


def _replay(rec: Path, build: Path, capsys: pytest.CaptureFixture[str], *extra: str
            ) -> tuple[int, str, str]:
    rc = main(["replay", str(rec), "--build-dir", str(build), *extra])
    out, err = capsys.readouterr()
    return rc, out, err


def test_a_sil_recording_replays_bit_exact(sil_rec: tuple[Path, Path],
                                           capsys: pytest.CaptureFixture[str]) -> None:
    rec, build = sil_rec
    rc, out, err = _replay(rec, build, capsys)
    assert (rc, err) == (0, "")
    # every output and state compared per step, by CasADi and by the generated library (22
    # outputs + 29 states with the default design; the count follows the design's order)
    model = build_definitions(default_config()).model
    n = len(model.outputs) + len(model.states)
    assert out == f"replay bit-exact: {STEPS} steps, {n} signals, 0 mismatches\n"
    rc, out, _ = _replay(rec, build, capsys, "--json")
    import json

    doc = json.loads(out)
    assert rc == 0 and doc["bit_exact"] and doc["engines"] == ["casadi", "library"]
    assert doc["steps"] == STEPS and doc["mismatches"] == 0 and doc["gaps"] == 0
    assert doc["params_at_start_default"] and doc["param_writes"] == 0


def _edit(src: Path, dst: Path, name: str, sample: int, bit: int = 0) -> tuple[str, str]:
    """One bit of one recorded value flipped; (old, new) in hex."""
    rec = read_mf4(src)
    v = rec.data[name].copy()
    old = v[sample:sample + 1].view(np.uint64)[0]
    v[sample:sample + 1].view(np.uint64)[0] = old ^ np.uint64(1 << bit)
    rec.data[name] = v
    write_mf4(rec, dst)
    new = v[sample:sample + 1].view(np.uint64)[0]
    return f"0x{int(old):016x}", f"0x{int(new):016x}"


@pytest.mark.parametrize(("channel", "signal"), [("flap1_cmd_rad", "flap1_cmd_rad"),
                                                 ("inner_loop_k3",
                                                  "x.inner_loop_k3")])
def test_one_flipped_bit_is_caught_with_step_and_signal(
        sil_rec: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str],
        channel: str, signal: str) -> None:
    rec, build = sil_rec
    if channel not in read_mf4(rec).data:  # the state's name as the chain spells it
        pytest.fail(f"{channel} is not a channel of the recording")
    edited = tmp_path / "edited.mf4"
    sample = 9_000  # after the switch-on at 6 s: a value that moves
    old, new = _edit(rec, edited, channel, sample)
    rc, out, _ = _replay(edited, build, capsys, "--casadi-only")
    assert rc == 1
    step = sample + 1  # the step counter counts the step itself
    assert out == (f"replay mismatch at step {step}, signal {signal}: recorded {new} "
                   f"({_float(new)!r}), casadi {old} ({_float(old)!r})\n")


def _float(hex_bits: str) -> float:
    return float(np.array([int(hex_bits, 16)], dtype=np.uint64).view(np.float64)[0])


def test_a_flipped_bit_is_caught_by_the_library_too(
        sil_rec: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Both engines see it; JSON names the first (step order, CasADi before the library)."""
    import json

    rec, build = sil_rec
    edited = tmp_path / "edited.mf4"
    _edit(rec, edited, "flap3_cmd_rad", 12_345, bit=7)
    rc, out, _ = _replay(edited, build, capsys, "--json")
    doc = json.loads(out)
    assert rc == 1 and not doc["bit_exact"] and doc["mismatches"] == 1
    assert doc["first_mismatch"]["step"] == 12_346
    assert doc["first_mismatch"]["signal"] == "flap3_cmd_rad"


def test_other_definitions_are_refused_naming_both(
        sil_rec: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rec, build = sil_rec
    recorded = read_mf4(rec).meta["definition_sha256"]
    cfg = tmp_path / "other.toml"
    cfg.write_text("[reference]\nomega0_rad_s = 2.5\n")
    rc, out, err = _replay(rec, build, capsys, "--config", str(cfg))
    assert rc == 2 and out == "" and err.count("\n") == 1
    hashes = re.findall(r"\b[0-9a-f]{64}\b", err)
    assert hashes[0] == recorded and len(hashes) == 2 and hashes[1] != recorded
    assert f"config {cfg}" in err
    # the same recording with its hash edited, against the built-in definitions
    edited = tmp_path / "hash.mf4"
    shutil.copy(rec, edited)
    back = read_mf4(edited)
    back.meta["definition_sha256"] = "0" * 64
    write_mf4(back, edited)
    rc, _, err = _replay(edited, build, capsys)
    assert rc == 2 and err.count("\n") == 1 and "0" * 64 in err and recorded in err


def test_every_channel_has_a_unit_and_a_comment(sil_rec: tuple[Path, Path]) -> None:
    """asammdf's view of the file: units (or '1', dimensionless by declaration) and
    comments on every channel of every group, time axes included; the step counter an
    integer; the parameter writes a group of their own."""
    from asammdf import MDF

    rec, _ = sil_rec
    mdf = MDF(rec)
    try:
        seen = 0
        for gi, group in enumerate(mdf.groups):
            for ci, ch in enumerate(group.channels):
                sig = mdf.get(ch.name, gi, ci)
                assert str(sig.unit).strip(), f"{ch.name}: no unit"
                assert str(sig.comment).strip(), f"{ch.name}: no comment"
                seen += 1
        assert mdf.get(COUNTER).samples.dtype == np.uint32
        assert mdf.get("ctrl_enable").unit == DIMENSIONLESS
        model = build_definitions(default_config()).model
        n_states, n_params = len(model.states), len(model.params)  # the design's order
        assert len(mdf.groups) == 2 and seen > 8 + 22 + n_states + n_params
    finally:
        mdf.close()
    back = read_mf4(rec)
    assert back.params is not None and back.params.values.shape == (1, n_params)
    assert back.meta["source"] == "sil" and back.meta["initial_state"] == "reset"


def test_csv_reads_with_pandas_and_no_options(tmp_path: Path) -> None:
    import pandas as pd

    n = 50
    rec = Recording([COUNTER, "phi_rad", "ctrl_enable"],
                    {COUNTER: "step", "phi_rad": "rad", "ctrl_enable": ""},
                    {COUNTER: np.arange(n, dtype=float) + 3, "phi_rad": np.linspace(0, 1, n),
                     "ctrl_enable": np.ones(n)}, dtypes={COUNTER: "uint32"})
    write_csv(rec, tmp_path / "r.csv")
    df = pd.read_csv(tmp_path / "r.csv")
    assert list(df.columns) == ["t_s [s]", f"{COUNTER} [step]", "phi_rad [rad]",
                                f"ctrl_enable [{DIMENSIONLESS}]"]
    assert len(df) == n and df[f"{COUNTER} [step]"].dtype.kind == "i"
    assert np.array_equal(df["phi_rad [rad]"].to_numpy(), rec.data["phi_rad"])  # repr: exact


def _synthetic(counter: list[int], resets: list[int], p_steps: list[int]) -> Recording:
    c = np.array(counter, dtype=float)
    data = {COUNTER: c, "tm.resets": np.array(resets, dtype=float)}
    table = ParamTable(["k"], np.array(p_steps, dtype=np.uint64),
                       np.arange(len(p_steps), dtype=float).reshape(-1, 1) + 1.0)
    return Recording([COUNTER, "tm.resets"], {}, data, params=table)


def test_plan_restarts_at_resets_and_gaps_and_splits_at_parameter_writes() -> None:
    rec = _synthetic([10, 11, 12, 13, 14, 17, 18, 19, 20],
                     [0, 0, 0, 1, 1, 1, 1, 1, 1], [10, 19])
    states = np.arange(9, dtype=float).reshape(-1, 1) * 100
    x_init = np.array([-1.0])
    segments, gaps, missing, resets = plan(rec, x_init, states,
                                           np.array([10, 19]), np.array([[1.0], [2.0]]))
    got = [(s.first, s.last, None if s.x0 is None else float(s.x0[0]), float(s.p[0]))
           for s in segments]
    # sample 0 is the start (its recorded state); a reset before sample 3; samples 4→5
    # skip steps 15-16: sample 5 is the new start; the write at step 19 splits
    assert got == [(1, 3, 0.0, 1.0), (3, 5, -1.0, 1.0), (6, 7, 500.0, 1.0),
                   (7, 9, None, 2.0)]
    assert (gaps, missing, resets) == (1, 2, 1)


def test_sil_checks_its_record_path_before_the_run(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    afile = tmp_path / "afile"
    afile.write_text("x")
    out = afile / "sub" / "x.mf4"
    with pytest.raises(SystemExit) as stop:  # refused while the arguments are parsed
        main(["sil", "1", "--record", str(out), "--build-dir", str(tmp_path / "b")])
    assert stop.value.code == 2
    _, err = capsys.readouterr()
    assert err.count("\n") == 1 and err.startswith(f"sewt sil: {out}: cannot write")
    assert not (tmp_path / "b").exists()  # refused before anything was built


def test_a_gap_in_the_step_counter_is_not_a_proof(
        sil_rec: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Two samples taken out (a lost DAQ sample, as the live link can lose one): the steps
    around them still replay bit-exact from the state recorded after the gap, but the
    replay says it is incomplete and exits 1."""
    rec, build = sil_rec
    back = read_mf4(rec)
    keep = np.ones(back.samples, dtype=bool)
    keep[[5_000, 5_001]] = False
    back.data = {n: v[keep] for n, v in back.data.items()}
    edited = tmp_path / "gap.mf4"
    write_mf4(back, edited)
    rc, out, _ = _replay(edited, build, capsys, "--casadi-only")
    # 14,000 − 2 lost − 1 (the sample after the gap is the new start) replayed
    assert rc == 1
    assert out == f"replay incomplete: {STEPS - 3} steps bit-exact, 1 gaps (2 steps not in " \
                  "the recording)\n"
