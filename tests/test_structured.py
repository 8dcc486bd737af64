"""The structured inner loop (codegen/synthesis/structured.py), the shipped default: its
transfer functions against the stated formulas, the shipped file against a rebuild from its
parameters, and the whole loop (`sewt analyze`) against issue 11's checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sewt.codegen.chain import build_definitions
from sewt.codegen.config import default_config
from sewt.codegen.design_file import load_design
from sewt.codegen.synthesis import loop_analysis as la
from sewt.codegen.synthesis import structured as st
from sewt.host.sil import verify
from sewt.host.wing import load_wing

TS = 0.001


@pytest.fixture(scope="module")
def wing():
    return load_wing()


def test_transfer_functions_are_the_stated_ones(wing) -> None:
    """K(jω) column by column against the docstring's formulas, written out here by hand."""
    p = st.StructuredParams()
    k = st.continuous(wing, p)
    g0 = float(wing.dc_gain()[0, :4] @ [1.0, 1.0, 0.5, 0.5])
    for f in (0.3, 2.0, 8.5, 30.0):
        s = 2j * math.pi * f
        kk = k.freqresp(np.array([abs(s)]))[0]
        w, z = p.ref_omega_rad_s, p.ref_zeta
        wref = w * w / (s * s + 2 * z * w * s + w * w)
        wi, wl = 2 * math.pi * p.int_hz, 2 * math.pi * p.int_lp_hz
        integ = wi * wl / ((s + 0.02) * (s + wl))
        wc, wr = 2 * math.pi * p.gla_center_hz, 2 * math.pi * p.gla_lp_hz
        bp = 2 * p.gla_zeta * wc * s / (s * s + 2 * p.gla_zeta * wc * s + wc * wc)
        lp = wr * wr / (s * s + 1.4 * wr * s + wr * wr)
        w8 = 2 * math.pi * 8.5
        ll = (s / (w8 / math.sqrt(p.gla_lead_lag)) + 1) / (s / (w8 * math.sqrt(p.gla_lead_lag))
                                                           + 1)
        w2, z2 = 2 * math.pi * p.gla2_center_hz, p.gla2_zeta
        bp2 = 2 * z2 * w2 * s / (s * s + 2 * z2 * w2 * s + w2 * w2)
        gla = (p.gla_gain * bp * ll + p.gla2_gain * bp2) * lp
        track = np.array([1.0, 1.0, 0.5, 0.5])
        outer = np.array([0.0, 0.0, 1.0, 1.0])
        np.testing.assert_allclose(kk[:, 0], track * wref * (1 + integ) / g0, rtol=1e-9)
        np.testing.assert_allclose(kk[:, 1], -track * integ / g0
                                   + outer * gla * p.gla_mx_weight, rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(kk[:, 4], outer * gla * 0.5, rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(kk[:, 5], outer * gla * 0.5, rtol=1e-9, atol=1e-15)
        assert np.all(kk[:, 2:4] == 0)  # the inner accelerometers are not used
        assert np.all(kk[:2, 2:] == 0)  # the inner flaps get no acceleration feedback


def test_shipped_file_is_the_documented_parameters(wing) -> None:
    """codegen/designs/structured_inner_loop.json is `sewt design --method structured
    --name structured` for the shipped wing: same parameters, same matrices, and the
    metadata carries the μ bounds and the error-controller gains."""
    d = load_design("structured", TS)
    assert d.metadata["structured"] == st.StructuredParams().__dict__
    again = st.design(wing, st.StructuredParams(), TS, figures=False)
    for m in ("a", "b", "c", "d"):
        np.testing.assert_allclose(getattr(d, m), getattr(again, m), rtol=1e-12, atol=1e-15)
    assert d.metadata["plant_sha256"] == wing.digest()
    meta = d.metadata
    assert math.isfinite(meta["mu_rp_upper"]) and meta["mu_rp_upper"] == meta["mu_rp_upper_bound"]
    assert meta["mu_rs_upper_bound_discrete"] < 1.0 and meta["robustly_stable"]
    assert meta["loop_tuning"]["error_controller"] == st.StructuredParams().error_gains()
    assert meta["weights"]["ref_omega_rad_s"] == st.StructuredParams().ref_omega_rad_s
    assert max(abs(np.linalg.eigvals(d.a))) < 1.0


@pytest.mark.slow
def test_default_design_meets_the_envelope_and_margin_checks(wing) -> None:
    """docs/synthesis.md, measured: 0 of 1080 envelope points unstable, ±12.1 dB simultaneous
    disk margin, 75 % reduction at 8.5 Hz, gust amplification 1.161 (at 1.6 Hz); only the
    torsion target (+72 %, in conflict with the flap limit) is not met."""
    cfg = default_config()
    assert cfg.inner_loop.design_file == "structured"
    res = la.analyze(build_definitions(cfg), wing)
    assert res["envelope_points"] == 1080 and res["envelope_unstable_points"] == 0
    assert res["disk_margin_simultaneous_db"] >= 6.0
    assert res["gla_reduction_design_hz"] >= 0.66
    assert res["gla_amplification_max"] <= 1.2
    assert {k for k, ok in res["checks"].items() if not ok} == {"torsion"}


def test_release_overshoot_grows_with_a_slower_outer_loop_and_weaker_flaps(wing, tmp_path) -> None:
    """`release_overshoot_weak_deg`, the figure that keeps the tuning from trading the roll
    response on a weak wing for the gust amplification: Φ past its value at the stick's
    release, larger with weak flaps than nominal and larger with slower outer poles (the
    SIL: `sewt sil 1` at ×0.5 effectiveness overshoots the bank limit by 5.5° at a = 0.875,
    7.1° at a = 0.55)."""
    from dataclasses import replace

    from sewt.codegen.synthesis import closed_loop as cl
    from sewt.codegen.synthesis import loop_tuning as lt

    def overshoot(p: st.StructuredParams, flap_gain: float) -> float:
        path = tmp_path / f"d{p.outer_pole_1_s}.json"
        st.design(wing, p, TS, figures=False).save(path)
        cfg = default_config()
        cfg = cfg.model_copy(update={
            "inner_loop": cfg.inner_loop.model_copy(update={"design_file": str(path)}),
            "error_controller": cfg.error_controller.model_copy(update=p.error_gains())})
        lin = cl.linearize_chain(build_definitions(cfg))
        loop = cl.close(lin, cl.lift_wing(wing, TS), flap_gain=flap_gain)
        return lt.release_overshoot(loop, TS)["release_overshoot_weak_deg"]

    shipped = st.StructuredParams()
    weak = overshoot(shipped, lt.WEAK_FLAPS)
    assert weak > overshoot(shipped, 1.0) > 0.0
    assert overshoot(replace(shipped, outer_pole_1_s=st.OUTER_POLE_MIN_1_S), lt.WEAK_FLAPS) > weak


def test_d_scaling_survives_scales_beyond_the_float_range() -> None:
    """The μ bound's D search can wander to log-scales of ±700 where a channel barely
    couples; the scaled matrix then overflowed and the SVD raised (`sewt design --method
    structured --wing` at 20 m/s stopped with a traceback). Any D gives a valid bound, so the
    scales are clipped and the bound stays finite."""
    from sewt.codegen.synthesis import robust

    m = np.array([[0.5, 2.0], [0.0, 0.5]], dtype=complex)
    assert math.isfinite(robust._sigma(m, np.array([800.0, -800.0])))
    assert robust.mu_upper(m)[0] == pytest.approx(0.5, rel=1e-3)


def _wing_at_20_m_s(tmp_path):
    from pathlib import Path

    src = Path(__file__).parents[1] / "host" / "wing" / "wing_default.toml"
    text = src.read_text()
    assert "velocity_m_s = 30.0" in text
    wing = tmp_path / "wing_20ms.toml"
    wing.write_text(text.replace("velocity_m_s = 30.0", "velocity_m_s = 20.0"))
    return wing


@pytest.mark.slow
def test_structured_design_for_a_wing_at_another_airspeed(tmp_path, capsys) -> None:
    """A lab at 20 m/s designs its own loop: `sewt design --method structured --wing`
    writes a robustly stable design (it stopped in the μ bound's SVD before)."""
    from sewt.host.cli import main

    wing, out = _wing_at_20_m_s(tmp_path), tmp_path / "d.json"
    assert main(["design", "--method", "structured", "--wing", str(wing), "--out", str(out)]) == 0
    assert load_design(str(out), TS).metadata["robustly_stable"] is True


@pytest.mark.slow
def test_design_verify_flies_the_scenarios_and_says_which_fails(tmp_path, capsys) -> None:
    """`--verify`: the new design through SIL scenarios 1–4 on its wing. At 20 m/s without
    re-tuning the GLA (its parameters are the 30 m/s wing's) scenario 3 reduces the gust
    moment by 0.64 < 0.66: exit 1, and the JSON and the text say it is scenario 3."""
    import json

    from sewt.host.cli import main

    wing, out = _wing_at_20_m_s(tmp_path), tmp_path / "d.json"
    assert main(["design", "--method", "structured", "--wing", str(wing), "--out", str(out),
                 "--verify", "--build-dir", str(tmp_path / "b"), "--json"]) == 1
    doc = json.loads(capsys.readouterr().out)
    assert doc["robustly_stable"] is True and doc["sil_accepted"] is False
    verdicts = {n: r["accepted"] for n, r in doc["sil"].items()}
    assert verdicts == {"1": True, "2": True, "3": False, "4": True}
    assert doc["sil"]["3"]["gla_rms_reduction"] < 0.66
    text = "\n".join(verify.lines(doc["sil"]))  # the text output's lines
    assert "  sil 3: NOT accepted (gla_rms_reduction ≥ 0.66" in text
    assert "  sil 1: accepted; phi_overshoot_deg" in text


def test_tuning_reports_each_evaluation(wing, tmp_path) -> None:
    """`sewt design --tune-loop` shows progress over minutes of evaluations: the tuning
    calls back once per closed-loop evaluation, counting up to its budget."""
    seen: list[int] = []
    res = st.tune(default_config(), wing, str(tmp_path / "c.json"), max_evaluations=3,
                  on_evaluation=seen.append)
    assert seen == list(range(1, res.evaluations + 1)) and res.evaluations >= 3
