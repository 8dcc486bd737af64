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
from test_e2e_host import Rig, rig  # noqa: F401  (a live target and tunnel, for this module)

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
        assert len(kept.read_text().splitlines()) == 2 + rec.samples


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
