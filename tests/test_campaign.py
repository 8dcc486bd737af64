"""`sewt campaign` end to end: real Dask processes on loopback, the real SIL, real files.

- the embedded LocalCluster: a failing case is a row; a second run computes nothing; the
  report's reproduce command, run as `sewt sil`, gives the table's metrics bit for bit;
- an external `dask scheduler` and two `dask worker` processes (each building the library
  in its own folder: no shared filesystem), one SIGKILLed mid-run: each case once, metrics
  bit-identical to a local run;
- the campaign process SIGKILLed mid-run and restarted: no case lost, none twice.
"""

from __future__ import annotations

import json
import os
import signal
import struct
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pyarrow.parquet as pq
import pytest

from sewt.host.campaign import case, spec
from sewt.host.campaign.report import reproduce
from sewt.host.campaign.store import Store

# the `dask` CLI of this very Python: a `dask` found on PATH may belong to another Python
# (a venv over system packages has no script of its own), whose workers cannot import sewt
DASK = [sys.executable, "-m", "dask"]

# short scenario 1 cases (stick on 0.5-2 s, 3 s in all): a fraction of a second each
SHORT = """\
[campaign]
scenario = 1

[fixed]
"scenario.t_on" = 0.5
"scenario.t_release" = 2.0
"scenario.duration" = 3.0

[[vary]]
key = "scenario.rate_deg_s"
values = [{rates}]

[[vary]]
key = "wing.flow.velocity_m_s"
values = [{speeds}]

[record]
metrics = ["phi_max_deg"]
"""


def bits(x: float) -> str:
    return struct.pack("<d", x).hex()


def first_mismatch(row: dict[str, Any], ref: dict[str, Any]) -> str | None:
    """First metric whose IEEE bit pattern differs (both values in hex), or None."""
    for key, value in ref.items():
        if key.startswith("metric.") and bits(row[key]) != bits(value):
            return f"case {ref['case']} {key}: table {bits(row[key])} local {bits(value)}"
    return None


def sewt(*args: str, env: dict[str, str], cwd: Path, **kw: Any) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "sewt.host.cli", *args], env=env, cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def rows_in(out: Path) -> list[dict[str, Any]]:
    """Rows of the part files written so far (a part may vanish under compaction)."""
    rows = []
    for f in sorted((out / "parts").glob("part-*.parquet")):
        try:
            rows += pq.read_table(f).to_pylist()
        except (FileNotFoundError, OSError):
            pass
    return rows


@pytest.fixture(scope="module")
def lib(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One library folder for the embedded clusters of this module (built once), laid out as
    `sewt sil --build-dir DIR` has it (DIR/sil/<config>)."""
    return tmp_path_factory.mktemp("build") / "sil"


@pytest.fixture
def env(lib: Path) -> dict[str, str]:
    e = dict(os.environ)
    e["SEWT_CAMPAIGN_BUILD"] = str(lib)
    e["SEWT_CAMPAIGN_BATCH_ROWS"] = "1"  # a part per case: progress is visible on disk
    return e


def local_rows(s: spec.Spec, build: Path) -> dict[str, dict[str, Any]]:
    """The same cases run in this process, without Dask."""
    os.environ["SEWT_CAMPAIGN_BUILD"] = str(build)
    try:
        return {t["case_hash"]: case.run_case(t) for t in s.tasks}
    finally:
        del os.environ["SEWT_CAMPAIGN_BUILD"]


@pytest.mark.slow
def test_reproduce_command_gives_the_rows_metrics(tmp_path: Path, lib: Path) -> None:
    """The report's `sewt sil` command of a case (its wing as a file, its gust amplitude as
    a flag) gives the metrics of its row bit for bit."""
    p = tmp_path / "spec.toml"
    p.write_text("""\
[campaign]
scenario = 3

[fixed]
"scenario.amplitude_m_s" = 0.4
"wing.flaps.cl_delta_per_rad" = 1.4
""")
    s = spec.load(p)
    row = local_rows(s, lib)[s.tasks[0]["case_hash"]]
    assert row["error"] is None, row["error"]
    command = reproduce(s, row, tmp_path / "out")
    assert "--gust-amplitude 0.4" in command and "--wing" in command, command
    r = subprocess.run([sys.executable, "-m", "sewt.host.cli", *command.split()[1:],
                        "--build-dir", str(lib.parent)], capture_output=True, text=True,
                       cwd=tmp_path, timeout=300)
    sil = json.loads(r.stdout)
    m = json.loads(row["metrics_json"])
    assert m
    for key, value in m.items():
        if isinstance(value, float):
            assert bits(sil[key]) == bits(value) == bits(row[f"metric.{key}"]), key
        else:
            assert sil[key] == value, key


@pytest.fixture
def dask_cluster(tmp_path: Path) -> Iterator[tuple[str, list[subprocess.Popen[bytes]]]]:
    """A `dask scheduler` and two `dask worker` processes on loopback (port 0: the scheduler
    picks a free one and writes it to its scheduler file). No nanny: a killed worker stays
    dead. Each worker runs in a folder of its own and builds its own library there."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("SEWT_CAMPAIGN")}
    started: list[subprocess.Popen[bytes]] = []
    sched_file = tmp_path / "scheduler.json"
    try:
        started.append(subprocess.Popen(
            [*DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(sched_file)], cwd=tmp_path, env=env,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        deadline = time.monotonic() + 60
        while not sched_file.is_file() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        for name in ("wA", "wB"):
            home = tmp_path / name
            home.mkdir()
            started.append(subprocess.Popen(
                [*DASK, "worker", address, "--name", name, "--nthreads", "1", "--no-nanny",
                 "--no-dashboard", "--host", "127.0.0.1", "--local-directory", str(home)],
                cwd=home, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client

        with Client(address, timeout="30s") as c:
            c.wait_for_workers(2, timeout=120)
        yield address, started
    finally:
        for proc in reversed(started):  # only what this fixture started, by its own handle
            if proc.poll() is None:
                proc.terminate()
        for proc in started:
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def worker_address(address: str, name: str) -> str:
    from distributed import Client

    with Client(address, timeout="30s") as c:
        return next(a for a, w in c.scheduler_info()["workers"].items() if w["name"] == name)


@pytest.mark.slow
def test_external_cluster_worker_killed_mid_run(tmp_path: Path, env: dict[str, str],
                                                lib: Path,
                                                dask_cluster: tuple[str, list]) -> None:
    address, procs = dask_cluster
    worker_a, a_addr = procs[1], worker_address(address, "wA")
    p = tmp_path / "spec.toml"
    p.write_text(SHORT.format(rates="10.0, 12.0, 15.0, 18.0", speeds="25.0, 30.0"))
    s = spec.load(p)
    out = tmp_path / "out"
    run = sewt("campaign", str(p), "--scheduler", address, "--out", str(out), "--json",
               env=env, cwd=tmp_path)
    deadline = time.monotonic() + 240
    while run.poll() is None and time.monotonic() < deadline:
        done = rows_in(out)
        if any(r["worker"] == a_addr for r in done):
            break
        time.sleep(0.05)
    if run.poll() is not None:
        stdout, stderr = run.communicate()
        raise AssertionError(f"the campaign ended (exit {run.returncode}) before worker A "
                             f"finished a case: {stderr[-2000:]}")
    done_at_kill = len(rows_in(out))
    os.kill(worker_a.pid, signal.SIGKILL)
    worker_a.wait()
    stdout, stderr = run.communicate(timeout=300)
    assert run.returncode == 0, stderr
    assert done_at_kill < len(s.tasks)
    doc = json.loads(stdout)
    assert (doc["cases"], doc["computed"], doc["failed"]) == (8, 8, 0), doc

    table = pq.read_table(out / "cases.parquet").to_pylist()
    hashes = [r["case_hash"] for r in table]
    assert sorted(hashes) == sorted(t["case_hash"] for t in s.tasks)  # each exactly once
    by_worker = {r["worker"] for r in table}
    assert a_addr in by_worker and len(by_worker) == 2  # A worked, then B took the rest
    local = local_rows(s, lib)
    for row in table:
        ref = local[row["case_hash"]]
        assert ref["error"] is None and row["definition_hash"] == ref["definition_hash"]
        assert (mismatch := first_mismatch(row, ref)) is None, mismatch


@pytest.mark.slow
def test_campaign_sigkilled_mid_run_resumes_then_all_cached(tmp_path: Path,
                                                           env: dict[str, str]) -> None:
    p = tmp_path / "spec.toml"
    # 150 m/s: the wing flutters; those cases fail and are rows with their error
    # 16 cases: on a quiet machine 8 short ones were all done before the kill could land
    p.write_text(SHORT.format(rates="8.0, 9.0, 10.0, 11.0, 12.0, 13.0, 14.0, 15.0",
                              speeds="30.0, 150.0"))
    n = len(spec.load(p).tasks)
    out = tmp_path / "out"
    args = ("campaign", str(p), "--workers", "1", "--out", str(out), "--json")
    # its own session: the SIGKILL takes the campaign and the cluster it started, nothing else
    run = sewt(*args, env=env, cwd=tmp_path, start_new_session=True)
    deadline = time.monotonic() + 240
    while run.poll() is None and len(rows_in(out)) < 2 and time.monotonic() < deadline:
        time.sleep(0.02)
    assert run.poll() is None, "the campaign ended before it could be killed"
    os.killpg(run.pid, signal.SIGKILL)
    run.communicate()
    assert not (out / "cases.parquet").exists()
    before = {r["case_hash"] for r in rows_in(out)}
    assert 2 <= len(before) < n

    again = sewt(*args, env=env, cwd=tmp_path)
    stdout, stderr = again.communicate(timeout=300)
    assert again.returncode == 1, stderr  # cases failed: exit 1, the campaign completed
    doc = json.loads(stdout)
    assert (doc["cases"], doc["cached"], doc["computed"]) == (n, len(before), n - len(before))
    assert (doc["failed"], doc["engine"], doc["workers"]) == (n // 2, "dask", 1)
    assert doc["accepted"] + doc["rejected"] == n // 2
    assert f"{n}/{n} cases ({len(before)} cached, " in stderr
    hashes = [r["case_hash"] for r in Store(out).read().to_pylist()]
    assert len(hashes) == len(set(hashes)) == n
    table = pq.read_table(out / "cases.parquet").to_pylist()
    assert sorted(r["case_hash"] for r in table) == sorted(hashes)  # compacted, no duplicate
    for r in table:
        failed = r["wing.flow.velocity_m_s"] == 150.0
        assert (r["error"] is not None) == failed, r["error"]
        assert not failed or "not stable" in r["error"]

    third = sewt(*args, env=env, cwd=tmp_path)
    stdout, stderr = third.communicate(timeout=300)
    doc = json.loads(stdout)
    assert (doc["cached"], doc["computed"]) == (n, 0), stderr
    assert Path(doc["report"]).is_file() and (out / "acceptance_map.png").is_file()


def test_non_finite_signal_is_the_cases_error() -> None:
    """A trace with a NaN fails its case naming the signal and the time (the run_case path
    turns the raise into the row's error)."""
    import numpy as np

    from sewt.host.sil.runner import Trace

    t = np.arange(5) * 0.001
    phi = np.array([0.0, 0.1, np.inf, np.nan, 0.0])
    z = np.zeros(5)
    tr = Trace(t, z, z, z, z, {"p_rad_s": z, "phi_rad": phi}, np.zeros((5, 4)), z, z)
    with pytest.raises(FloatingPointError, match=r"non-finite state: phi_rad = inf at "
                       r"t = 0\.002 s"):
        case.check_finite(tr)
    case.check_finite(Trace(t, z, z, z, z, {"phi_rad": z}, np.zeros((5, 4)), z, z))
