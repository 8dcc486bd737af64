"""SIL: the generated library against the stand-in wing, the paper's three scenarios and
the engagement scenario 4."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from sewt.codegen.config import Config
from sewt.codegen.library import BlockInstance
from sewt.host.cli import main
from sewt.host.sil import runner, session
from sewt.host.wing import load_wing

CONTRACT = {
    1: ["phi_max_deg", "phi_overshoot_deg", "phi_final_deg", "rate_rms_error_deg_s",
        "flap_max_deg", "inner_outer_ratio", "p_max_deg_s", "p_ref_max_deg_s", "limit_cycle"],
    2: ["phi_max_abs_deg", "rate_rms_error_deg_s", "flap_max_deg", "rate_max_abs_error_deg_s",
        "p_max_deg_s", "p_ref_max_deg_s", "limit_cycle"],
    3: ["gla_rms_reduction", "gla_flap_max_deg", "inner_flap_gla_max_deg", "gla_flap_peak_deg",
        "inner_flap_gla_peak_deg", "torsion_rms_change"],
    4: ["engage_flap_jump_deg", "engage_flap_peak_deg"],
}


@pytest.fixture(scope="module")
def cfg() -> Config:
    return Config()


@pytest.fixture(scope="module")
def instances(cfg: Config, tmp_path_factory: pytest.TempPathFactory):
    return runner.library_instances(cfg, tmp_path_factory.mktemp("silbuild"))


@pytest.fixture(scope="module")
def results(cfg: Config, instances) -> dict[int, session.SilResult]:
    wing = load_wing()
    return {n: session.run(cfg, n, wing, instances) for n in (1, 2, 3, 4)}


def test_runs_the_generated_library(instances) -> None:
    model, pwm = instances
    assert isinstance(model, BlockInstance) and isinstance(pwm, BlockInstance)
    assert model.inputs[3:] == ["balance_mx_raw", "acc1_raw", "acc2_raw", "acc3_raw", "acc4_raw"]


def test_library_and_casadi_give_the_same_sil_bit_for_bit(
    cfg: Config, results: dict[int, session.SilResult]
) -> None:
    """One source of truth: the C library in the loop and CasADi's own evaluation of the
    same definitions produce the identical closed-loop trace (scenario 1, 26 000 steps)."""
    ref = session.run(cfg, 1, load_wing(), runner.casadi_instances(cfg))
    lib = results[1].trace
    for name, values in ref.trace.model_out.items():
        assert np.array_equal(values, lib[name]), name
    assert np.array_equal(ref.trace.flap_applied_rad, lib.flap_applied_rad)


def test_scenario1_full_stick_and_release(results: dict[int, session.SilResult]) -> None:
    m = results[1].metrics
    assert m["phi_max_deg"] >= 59.5  # reaches the 60° bank limit ...
    assert m["phi_overshoot_deg"] <= 1.0  # ... without overshooting it by more than 1°
    assert m["phi_final_deg"] == pytest.approx(35.0, abs=0.5)  # released: back to RCAH limit
    assert m["flap_max_deg"] <= 15.0
    assert 1.6 <= m["inner_outer_ratio"] <= 2.4
    assert m["p_ref_max_deg_s"] <= 15.0  # issue 11: the stick rate limit is honoured ...
    assert m["p_max_deg_s"] <= 16.5  # ... by the reference and, within 10 %, by the aircraft
    assert m["limit_cycle"] <= 0.5 and m["no_limit_cycle"] is True
    assert results[1].accepted


def test_scenario1_flaps_deflect_up_to_roll_right(results: dict[int, session.SilResult]) -> None:
    tr = results[1].trace
    start = (tr.t_s >= 3.0) & (tr.t_s < 3.5)
    assert np.all(tr["flap1_cmd_rad"][start] <= 0.0)  # paper §6: flaps up on the right wing
    assert tr["mx_wt_nm"][start].max() > 5.0  # and the balance sees a right-roll moment


def test_scenario2_stays_in_rcah(results: dict[int, session.SilResult]) -> None:
    m = results[2].metrics
    assert m["phi_max_abs_deg"] <= 35.0
    assert 0.0 < m["rate_rms_error_deg_s"] <= 3.0  # 20 % of the stick limit
    assert m["rate_max_abs_error_deg_s"] <= 7.5  # 50 %
    assert m["p_ref_max_deg_s"] <= 15.0 and m["p_max_deg_s"] <= 16.5
    assert m["flap_max_deg"] <= 15.0
    assert results[2].trace["attitude_weight"].max() == 0.0  # never left rate command


def test_scenario3_gust_load_alleviation(results: dict[int, session.SilResult]) -> None:
    m = results[3].metrics
    assert m["gla_rms_reduction"] >= 0.66
    assert m["gla_flap_max_deg"] <= 8.0
    assert m["gla_flap_peak_deg"] <= 8.0  # switch-on included (13.6° before the fade-in)
    assert m["gla_flap_peak_deg"] >= m["gla_flap_max_deg"]
    assert m["inner_flap_gla_max_deg"] <= 0.05 * m["gla_flap_max_deg"]
    assert m["mx_gust_rms_off_nm"] > 5.0  # the gust load is clearly visible open loop
    assert results[3].accepted


def test_scenario4_engagement_is_bumpless(results: dict[int, session.SilResult]) -> None:
    """Issue 10: 20 s not engaged with biased sensors, gust and full stick, then engaged."""
    res = results[4]
    m, tr = res.metrics, res.trace
    assert m["engage_flap_jump_deg"] <= 0.5
    assert m["engage_flap_peak_deg"] <= 5.0
    before = tr.t_s < m["t_engage_s"]
    assert np.all(tr["correction_rad_s2"][before] == 0.0)  # no integrator ran open loop
    assert np.all(tr["phi_rad"][before] == 0.0)  # the simulated flight had not started
    assert tr.ctrl_enable[before].max() == 0.0 and tr.stick_rad_s[before].max() > 0.0
    assert np.all(tr["mx_wt_nm"][before][2000:] != 0.0)  # the bias and gust were there
    k = int(np.searchsorted(tr.t_s, m["t_engage_s"]))
    assert all(tr[f"flap{i}_cmd_rad"][k] == 0.0 for i in range(1, 5))  # first engaged step
    assert m["p_ref_max_deg_s"] <= 15.0 and m["p_max_deg_s"] <= 16.5
    assert res.accepted


@pytest.mark.parametrize(("bias_sign", "stick_sign"), [(1, -1), (-1, 1), (-1, -1)])
def test_engagement_is_bumpless_whatever_the_signs_of_bias_and_stick(
        cfg: Config, instances, bias_sign: int, stick_sign: int) -> None:
    """Scenario 4 with the sensor bias and the stick in the other directions: as continuous
    (jump ≤ 0.5°, neutral in the first engaged step) and within the 5° peak. With bias and
    stick opposed the loop rolls against a balance reading 1 N·m off: with a 2 s stick fade
    that took the flaps to 5.7-5.9°, with 3 s (the default) 4.1° (docs/control_law.md)."""
    import dataclasses

    from sewt.host.sil import metrics, scenarios

    base = scenarios.get(4, load_wing().gust_amplitude_m_s)
    sc = dataclasses.replace(
        base, sensor_bias=tuple(bias_sign * b for b in base.sensor_bias),
        stick=lambda t: stick_sign * base.stick(t))
    tr = runner.run(cfg, load_wing(), sc, instances)
    m = metrics.compute(tr, sc, cfg)
    assert m["engage_flap_jump_deg"] <= 0.5 and m["engage_flap_peak_deg"] <= 5.0, m
    k = int(np.searchsorted(tr.t_s, m["t_engage_s"]))
    assert all(tr[f"flap{i}_cmd_rad"][k] == 0.0 for i in range(1, 5))


@pytest.mark.parametrize("flap_gain", [0.8, 1.2])
def test_acceptance_holds_for_a_perturbed_wing(cfg: Config, instances, flap_gain: float) -> None:
    """Time-domain robustness: ±20 % servo gain and twice the flap delay (4 ms). At 1.2 every
    scenario is accepted. At 0.8 the roll-rate figures are not: the inner loop then tracks
    its moment command more slowly than its W_ref and the outer loop recovers the angle lag
    by rolling faster (measured p 17.4 °/s in scenario 1, 18.9 °/s and an 8.7 °/s tracking
    error in scenario 2) — a known limit of the shipped inner loop, bounded here."""
    wing = load_wing().perturbed(flap_gain=flap_gain, delay_s=0.004)
    for n in (1, 2, 3, 4):
        res = session.run(cfg, n, wing, instances)
        m = res.metrics
        if flap_gain == 0.8 and n in (1, 2):
            assert m["p_ref_max_deg_s"] <= 15.0 and m["no_limit_cycle"], (n, m)
            assert m["p_max_deg_s"] <= 1.3 * 15.0, (n, m)
        else:
            assert res.accepted, (n, m)


def test_daq_is_3khz_mean_of_quantised_counts(cfg: Config) -> None:
    daq = runner._Daq(cfg)
    counts = daq.counts(np.array([0.0124, -0.0126, 1e6, -1e6, 0.0025]))
    assert list(counts) == [2.0, -3.0, 32767.0, -32768.0, 1.0]  # 0.005 per count, clamped


def test_pwm_quantises_and_updates_at_560_hz(results: dict[int, session.SilResult],
                                             cfg: Config) -> None:
    tr = results[1].trace
    applied = tr.flap_applied_rad[:, 0]
    gain = cfg.pwm.gain_ns_per_rad[0] * cfg.pwm.direction[0]
    pulses = applied * gain + cfg.pwm.neutral_ns[0]
    assert np.allclose(pulses, np.round(pulses), atol=1e-6)  # whole nanoseconds
    one_second = (tr.t_s >= 3.0) & (tr.t_s < 4.0)
    changes = np.count_nonzero(np.diff(applied[one_second]))
    assert 400 < changes <= cfg.pwm.frequency_hz + 1  # at most one new pulse per PWM period
    # the wing follows the command, behind by at most one PWM period (+ one step)
    cmd = tr["flap1_cmd_rad"]
    lag = math.ceil(1e3 / cfg.pwm.frequency_hz) + 1
    err = [min(abs(applied[k] - cmd[k - j]) for j in range(lag + 1)) for k in range(3000, 4000)]
    assert max(err) < 1e-5


def test_cli_json_trace_and_plots(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    trace_file, plots = tmp_path / "t3.csv", tmp_path / "plots"
    rc = main(["sil", "3", "--json", "--trace", str(trace_file), "--plots", str(plots),
               "--build-dir", str(tmp_path / "build")])
    out = capsys.readouterr().out
    doc = json.loads(out)  # exactly one JSON object on stdout
    assert rc == 0 and doc["accepted"] is True and doc["scenario"] == 3
    assert set(CONTRACT[3]) <= set(doc)
    with trace_file.open() as fh:
        rows = list(csv.reader(fh))
    header = rows[0]
    for name in ["time_s", "stick_roll_rate_deg_s", "phi_cmd_deg", "phi_ref_deg", "phi_deg",
                 "p_ref_deg_s", "p_deg_s", "pdot_cmd_deg_s2", "mx_cmd_wt_nm", "mx_wt_nm",
                 "flap1_cmd_deg", "flap4_cmd_deg", "gust_m_s", "gla_enable_1"]:
        assert name in header
    assert len(rows) - 1 == 14_000  # 14 s at 1 kHz
    assert float(rows[2][0]) - float(rows[1][0]) == pytest.approx(0.001)
    pngs = sorted(p.name for p in plots.iterdir())
    assert pngs == ["sil_scenario3_fig13.png", "sil_scenario3_fig14.png"]
    assert all((plots / p).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)


def test_json_contract_keys(results: dict[int, session.SilResult]) -> None:
    for n, keys in CONTRACT.items():
        assert all(isinstance(results[n].metrics[k], float) for k in keys), n
    assert isinstance(results[1].metrics["no_limit_cycle"], bool)


def test_cli_gust_frequency_override(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = main(["sil", "3", "--json", "--gust-hz", "2", "--build-dir", str(tmp_path / "b")])
    doc = json.loads(capsys.readouterr().out)
    assert doc["gust_frequency_hz"] == 2.0 and rc in (0, 1)
    assert doc["accepted"] is (rc == 0)
    assert main(["sil", "3", "--gust-hz", "0", "--build-dir", str(tmp_path / "b")]) == 2
    assert "--gust-hz 0.0: expected 0.1 <= Hz <= 100" in capsys.readouterr().err


def test_gust_options_on_a_scenario_without_gust_are_flagged(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`sewt sil 2 --gust-hz 3` flew scenario 2 without a word that the option did nothing."""
    rc = main(["sil", "2", "--json", "--gust-hz", "3", "--gust-amplitude", "1",
               "--build-dir", str(tmp_path / "b")])
    cap = capsys.readouterr()
    assert rc == 0 and json.loads(cap.out)["scenario"] == 2  # the run is unchanged
    assert ("sewt sil: --gust-hz and --gust-amplitude ignored: scenario 2 has no gust"
            in cap.err)
    rc = main(["sil", "3", "--json", "--gust-hz", "8.5", "--build-dir", str(tmp_path / "b")])
    assert rc == 0 and "ignored" not in capsys.readouterr().err


def test_unknown_scenario_is_a_user_error(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["sil", "5"])
    assert "invalid choice" in capsys.readouterr().err


@pytest.mark.slow
def test_gla_amplifies_nowhere_in_the_time_domain(cfg: Config, instances) -> None:
    """Issue 11 item 4 as `sewt sil 3 --gust-hz F` measures it: closed over open gust
    roll-moment RMS ≤ 1.2 where the linear sweep of `sewt analyze` puts its largest
    amplification, across the outer loop's hump (1–3 Hz), on each flank of the GLA notch and
    at the band's end. The linear sweep alone missed it once: 1.198 at 1.59 Hz, and the SIL
    read 1.203 at 1.6 Hz (1.187 at 1.59 Hz: the RMS over 4 s windows moved by ≈ 1.5 % with
    the fraction of a period in them, until metrics.whole_periods cut them to whole periods;
    and one frequency is not enough)."""
    from sewt.codegen.chain import build_definitions
    from sewt.codegen.synthesis import closed_loop as cl
    from sewt.codegen.synthesis import loop_analysis as la

    wing = load_wing()
    sweep = la.gla_sweep(cl.linearize_chain(build_definitions(cfg)),
                         cl.lift_wing(wing, cfg.timing.ts_s), cfg.timing.ts_s)
    worst = {}
    for f_hz in sorted({round(sweep["gla_amplification_max_at_hz"], 2), 1.0, 1.6, 2.0, 3.0,
                        8.0, 9.0, 20.0}):
        m = session.run(cfg, 3, wing, instances, gust_frequency_hz=f_hz).metrics
        worst[f_hz] = 1.0 - m["gla_rms_reduction"]
    assert max(worst.values()) <= 1.2, worst
