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
    """docs/synthesis.md, measured: 0 of 1080 envelope points unstable, ±11.6 dB simultaneous
    disk margin, 75 % reduction at 8.5 Hz, gust amplification 1.198 (at 1.6 Hz); only the
    torsion target (+72 %, in conflict with the flap limit) is not met."""
    cfg = default_config()
    assert cfg.inner_loop.design_file == "structured"
    res = la.analyze(build_definitions(cfg), wing)
    assert res["envelope_points"] == 1080 and res["envelope_unstable_points"] == 0
    assert res["disk_margin_simultaneous_db"] >= 6.0
    assert res["gla_reduction_design_hz"] >= 0.66
    assert res["gla_amplification_max"] <= 1.2
    assert {k for k, ok in res["checks"].items() if not ok} == {"torsion"}
