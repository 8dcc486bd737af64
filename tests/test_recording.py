"""Recordings on disk: written beside the target and renamed, never lost on a failed write,
the output path checked before the recording starts."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from test_e2e_host import K_RATE, Rig, rig  # noqa: F401  (a live target and tunnel, for this module)

from sewt.codegen.chain import build_definitions
from sewt.codegen.config import default_config
from sewt.errors import UserError
from sewt.host.recording import COUNTER, Recording, read_mf4, write_csv, write_mf4


def _rec(n: int = 500) -> Recording:
    names = [COUNTER, "phi_rad"]
    data = {COUNTER: np.arange(n, dtype=float) + 7.0, "phi_rad": np.sin(np.arange(n) * 0.01)}
    return Recording(names, {COUNTER: "", "phi_rad": "rad"}, data, {"design": "test"})


@pytest.mark.parametrize("write", [write_mf4, write_csv])
def test_an_existing_file_is_replaced_not_rewritten(tmp_path: Path, write) -> None:
    """A reader of the old file (here a hard link to it) keeps the old data intact until the
    new file is complete and renamed over it; no temporary is left behind."""
    out = tmp_path / f"rec{'.mf4' if write is write_mf4 else '.csv'}"
    write(_rec(100), out)
    old = out.read_bytes()
    os.link(out, tmp_path / "held")
    write(_rec(300), out)
    assert (tmp_path / "held").read_bytes() == old
    assert out.read_bytes() != old
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["held", out.name])


@pytest.mark.parametrize("write", [write_mf4, write_csv])
def test_a_failed_write_keeps_the_data_and_says_where(tmp_path: Path, write) -> None:
    out = tmp_path / "taken"
    (out / "inside").mkdir(parents=True)  # the rename onto a non-empty folder fails
    rec = _rec()
    with pytest.raises(UserError, match=r"cannot write the recording .*; it is kept in (\S+)"
                       ) as err:
        write(rec, out)
    kept = Path(re.search(r"kept in (\S+)$", str(err.value)).group(1))  # type: ignore[union-attr]
    assert kept.is_file() and kept.parent == tmp_path
    if write is write_mf4:
        back = read_mf4(kept)
        assert np.array_equal(back.data[COUNTER], rec.data[COUNTER])
        assert np.array_equal(back.data["phi_rad"], rec.data["phi_rad"])
    else:
        assert len(kept.read_text().splitlines()) == 1 + rec.samples


def test_mf4_keeps_the_name_it_is_given(tmp_path: Path) -> None:
    """asammdf would save `x.dat` as `x.mf4`; the file is where the user said."""
    out = tmp_path / "x.dat"
    write_mf4(_rec(), out)
    assert read_mf4(out).samples == 500
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.dat"]


def test_record_checks_its_output_before_recording(tmp_path: Path) -> None:
    """No session, no target: the unwritable --out is what is reported, so it is checked
    before anything connects (the recording would otherwise be lost at the end)."""
    afile = tmp_path / "afile"
    afile.write_text("x")
    for out in (afile / "sub" / "x.mf4", tmp_path):
        res = subprocess.run([sys.executable, "-m", "sewt.host.cli", "record", "--seconds", "60",
                              "--out", str(out), "--build-dir", str(tmp_path / "b")],
                             capture_output=True, text=True, timeout=120)
        assert res.returncode == 2, res.stderr
        assert res.stderr.count("\n") == 1 and res.stderr.startswith(f"sewt record: {out}: ")


def test_record_makes_no_folder_when_it_fails_before_recording(tmp_path: Path) -> None:
    """`--out nodir/sub/x.mf4` is writable (the folders are made with the file), but with no
    target to record from nothing may be left behind: the check itself makes no folder."""
    res = subprocess.run([sys.executable, "-m", "sewt.host.cli", "record", "--seconds", "60",
                          "--out", "nodir/sub/x.mf4", "--build-dir", str(tmp_path / "b")],
                         capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert res.returncode == 2 and res.stderr.count("\n") == 1, res.stderr
    assert "nodir" not in res.stderr  # the reason is the missing session, not the path
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_recording_stopped_early_keeps_what_it_took(rig: Rig, tmp_path: Path) -> None:  # noqa: F811
    """^C in the middle of a 10-minute `sewt record`: the samples taken are on disk."""
    import signal
    import time

    out = tmp_path / "long.mf4"
    proc = subprocess.Popen([sys.executable, "-m", "sewt.host.cli", "record", "--seconds", "600",
                             "--out", str(out), *rig.args()], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        first = proc.stdout.readline()  # printed once the DAQ runs
        if not first:  # it ended before recording: say why
            pytest.fail(f"sewt record ended early: {proc.communicate(timeout=60)[1]}")
        assert first.startswith("recording 600 s to "), first
        time.sleep(2.0)  # DAQ running for a while
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
        stdout = first + stdout
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130, stderr
    assert f"wrote {out}: " in stdout and "(stopped early)" in stdout, stdout
    assert stderr.strip().splitlines()[-1] == "sewt record: interrupted"  # after the progress
    rec = read_mf4(out)
    assert rec.samples > 0 and rec.meta["stopped_early"] == "1"
    assert rec.gaps() == (0, 0)


def _sewt(*args: str) -> None:
    from sewt.host.cli import main

    assert main(list(args)) == 0, args


def test_a_live_recording_replays_bit_exact(rig: Rig, tmp_path: Path) -> None:  # noqa: F811
    """vwt + sewt-target + the host on loopback: while `sewt record` runs, a parameter is
    written (and written back), the model is reset, the target armed, the controller
    switched on and the stick moved; `sewt replay` re-runs CasADi and the generated library
    over the recorded inputs and finds every output and state bit-exact, the writes at the
    steps they took effect, the reset where it happened."""
    import json
    import time

    out = tmp_path / "live.mf4"
    proc = subprocess.Popen([sys.executable, "-m", "sewt.host.cli", "record", "--seconds", "6",
                             "--out", str(out), "--csv", str(tmp_path / "live.csv"),
                             *rig.args()], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    b = rig.args()
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().startswith("recording 6 s to ")
        _sewt("set", "k_rate_1_s", "4.5", *b)
        time.sleep(0.3)
        _sewt("set", "k_rate_1_s", str(K_RATE), *b)  # arming needs the default set back
        _sewt("reset", *b)
        _sewt("arm", *b)
        _sewt("ctrl", "on", *b)
        _sewt("stick", "5", *b)
        time.sleep(1.0)
        _sewt("stick", "0", *b)
        _sewt("ctrl", "off", *b)
        _sewt("disarm", *b)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, stdout + stderr
    rec = read_mf4(out)
    assert rec.gaps() == (0, 0) and rec.meta["source"] == "live"
    assert rec.data["ctrl_enable"].max() == 1.0  # the model flew, not only tracked
    res = subprocess.run([sys.executable, "-m", "sewt.host.cli", "replay", str(out), "--json",
                          "--config", str(rig.config), *rig.args()],
                         capture_output=True, text=True, timeout=900)
    assert res.returncode == 0, res.stdout + res.stderr
    doc = json.loads(res.stdout)
    model = build_definitions(default_config()).model  # outputs + states: the design's order
    n = len(model.outputs) + len(model.states)
    assert doc["line"] == (f"replay bit-exact: {rec.samples - 1} steps, {n} signals, "
                           "0 mismatches")
    assert doc["param_writes"] == 2 and doc["resets"] == 1 and doc["gaps"] == 0
    assert doc["params_at_start_default"]  # the target's own hash of the set at the start


def test_live_channels_carry_units_comments_types_and_daq_time(
        rig: Rig, tmp_path: Path) -> None:  # noqa: F811
    """Every channel of a live recording has a unit (or '1') and the A2L's description;
    the target's counters are integers; the DAQ timestamps are a channel of their own
    beside the step-based time axis; the CSV has one header row of `name [unit]`."""
    from asammdf import MDF

    from sewt.host.cli import main
    from sewt.host.recording import DAQ_TIME

    out = tmp_path / "u.mf4"
    assert main(["record", "--seconds", "1", "--out", str(out), "--csv",
                 str(tmp_path / "u.csv"), *rig.args()]) == 0
    mdf = MDF(out)
    try:
        for gi, group in enumerate(mdf.groups):
            for ci, ch in enumerate(group.channels):
                sig = mdf.get(ch.name, gi, ci)
                assert str(sig.unit).strip() and str(sig.comment).strip(), ch.name
        assert mdf.get(COUNTER).samples.dtype == np.uint32
        assert mdf.get("tm.tet_sum_ns").samples.dtype == np.uint64
        assert mdf.get("phi_rad").samples.dtype == np.float64
        stamps = mdf.get(DAQ_TIME).samples
        assert stamps.dtype == np.uint64 and np.all(np.diff(stamps.astype(np.int64)) > 0)
        assert mdf.get("phi_rad").comment  # the A2L's description
    finally:
        mdf.close()
    import pandas as pd

    df = pd.read_csv(tmp_path / "u.csv")
    assert df.columns[0] == "t_s [s]" and f"{COUNTER} [" in df.columns[1]
    assert df[df.columns[1]].dtype.kind == "i"


def test_a_failed_final_write_keeps_the_recording(
        rig: Rig, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,  # noqa: F811
        capsys: pytest.CaptureFixture[str]) -> None:
    """The data is taken, then the last step of the write fails (a full disk, say): one
    line, exit 2, and the recording is on disk where the line says."""
    import errno

    from sewt.host import recording
    from sewt.host.cli import main

    def full(tmp: Path, path: Path) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    monkeypatch.setattr(recording, "_publish", full)
    out = tmp_path / "x.mf4"
    rc = main(["record", "--seconds", "1", "--out", str(out), *rig.args()])
    _, err = capsys.readouterr()
    last = err.strip().splitlines()[-1]  # the lines before it are the progress
    assert rc == 2 and "cannot write the recording" in last, err
    kept = Path(re.search(r"it is kept in (\S+)$", last).group(1))  # type: ignore[union-attr]
    assert not out.exists() and kept.parent == tmp_path
    back = read_mf4(kept)
    assert back.samples > 0 and back.gaps() == (0, 0)
