"""Inner-loop synthesis: the shipped robust design is checked, a short synthesis runs."""

from __future__ import annotations

import json
import math
from pathlib import Path

import control as ct
import numpy as np
import pytest
from scipy.signal import cont2discrete

from sewt.codegen.design_file import load_design
from sewt.codegen.synthesis import analysis, hinf, robust
from sewt.codegen.synthesis import generalized_plant as gp
from sewt.codegen.synthesis.lti import SS, lft_lower, tf_ss, tustin
from sewt.codegen.synthesis.run import allocate, nominal_plant, synthesize
from sewt.codegen.synthesis.weights import Weights
from sewt.host.cli import main
from sewt.host.wing import load_wing

TS = 0.001


@pytest.fixture(scope="module")
def wing():
    return load_wing()


@pytest.fixture(scope="module")
def plant(wing):
    return gp.build(wing, Weights())


@pytest.fixture(scope="module")
def shipped():
    return load_design("robust", TS)


def _kv(design) -> SS:
    """The three allocation directions back from K = B_alloc K_v (B_alloc has full column rank)."""
    pinv = np.linalg.pinv(gp.B_ALLOC)
    kv = SS(design.a, design.b, pinv @ design.c, pinv @ design.d, TS)
    assert np.allclose(gp.B_ALLOC @ kv.c, design.c) and np.allclose(gp.B_ALLOC @ kv.d, design.d)
    return kv


def test_shipped_design_is_for_the_shipped_wing(shipped, wing) -> None:
    meta = shipped.metadata
    assert not shipped.placeholder
    assert meta["plant_sha256"] == wing.digest(), "wing changed: re-run `sewt design`"
    assert meta["weights"] == Weights().as_dict(), "weights changed: re-run `sewt design`"
    assert meta["robustly_stable"] is True
    assert meta["mu_rs_upper_bound_discrete"] < 1.0


def test_shipped_design_stabilises_the_discrete_loop_with_the_delay(shipped, wing) -> None:
    for gla in (True, False):
        stable, rho = analysis.discrete_loop(wing, allocate(_kv(shipped)), gla=gla)
        assert stable and rho < 1.0
    # one more sample of latency than assumed still leaves it stable
    assert analysis.discrete_loop(wing, allocate(_kv(shipped)), compute_delay_samples=2)[0]


def test_shipped_design_is_robustly_stable_for_eq9_uncertainty(shipped, plant) -> None:
    kc = analysis.inverse_tustin(_kv(shipped))
    mu, _, nominal = analysis.rs_mu(plant, kc)
    assert nominal
    assert mu < 1.0
    assert mu == pytest.approx(shipped.metadata["mu_rs_upper_bound_discrete"], rel=1e-3)


def test_shipped_design_norm_recomputed_independently(shipped, plant) -> None:
    """γ by python-control's own closed loop and AB13DD, not by our LFT code."""
    kc = analysis.inverse_tustin(_kv(shipped))
    pn = nominal_plant(plant)
    p_sys = ct.ss(pn.a, pn.b, pn.c, pn.d)
    k_sys = ct.ss(kc.a, kc.b, kc.c, kc.d)
    cl = p_sys.lft(k_sys, nu=plant.ncon, ny=plant.nmeas)
    # python-control's lft uses u = K y as well (lower LFT)
    assert np.max(np.linalg.eigvals(cl.A).real) < 0
    norm = float(ct.norm(cl, "inf"))
    assert norm <= shipped.metadata["gamma"] * 1.0001
    assert norm == pytest.approx(shipped.metadata["gamma_recomputed_reduced"], rel=1e-3)


def test_shipped_design_meets_the_allocation(shipped, wing) -> None:
    kc = allocate(analysis.inverse_tustin(_kv(shipped)))
    alloc = analysis.allocation(wing, kc)
    assert 1.6 <= alloc["track_inner_over_outer"] <= 2.4
    assert alloc["gla_inner_over_outer"] <= 0.05
    # and as static structure: the tracking path drives the flaps 1 : 1 : ½ : ½ at DC
    eye = np.eye(shipped.order)
    dc = shipped.c @ np.linalg.solve(eye - shipped.a, shipped.b) + shipped.d
    ff = dc[:, 0]
    assert ff[0] == pytest.approx(ff[1]) and ff[2] / ff[0] == pytest.approx(0.5, abs=0.05)


def test_shipped_design_margins_are_stated_and_sane(shipped) -> None:
    margins = shipped.metadata["disk_margins_flap_inputs"]
    assert [m["flap"] for m in margins] == [1, 2, 3, 4]
    assert all(m["gain_margin_db"] > 6.0 and m["phase_margin_deg"] > 30.0 for m in margins)


def test_hinf_check_rejects_a_destabilising_controller(plant) -> None:
    """PITFALLS: never trust a synthesis result without checking the closed loop."""
    pn = nominal_plant(plant)
    k = hinf.controller_at(pn, plant.nmeas, plant.ncon, 10.0)
    assert k is not None
    ok, norm, _ = hinf.check(pn, k, plant.nmeas, plant.ncon, np.logspace(-1, 3, 20))
    assert ok and math.isfinite(norm)
    bad = SS(k.a, k.b, -50.0 * k.c, -50.0 * k.d)
    ok, norm, _ = hinf.check(pn, bad, plant.nmeas, plant.ncon, np.logspace(-1, 3, 20))
    assert not ok and norm == math.inf
    assert hinf.controller_at(pn, plant.nmeas, plant.ncon, 1e-3) is None  # γ below optimum


def test_mu_upper_bound_on_known_cases() -> None:
    rng = np.random.default_rng(0)
    d = np.diag(rng.normal(size=5) + 1j * rng.normal(size=5))
    scale = np.diag(np.exp(rng.normal(size=5)))
    m = scale @ d @ np.linalg.inv(scale)
    assert robust.mu_upper(m)[0] == pytest.approx(np.max(np.abs(np.diag(d))), rel=1e-3)
    # rank one: μ = Σ |a_i b_i| for complex scalar blocks, and the D-scaled bound is exact
    a = rng.normal(size=6) + 1j * rng.normal(size=6)
    b = rng.normal(size=6) + 1j * rng.normal(size=6)
    r1 = np.outer(a, b.conj())
    assert robust.mu_upper(r1)[0] == pytest.approx(np.sum(np.abs(a * b)), rel=2e-3)
    full = rng.normal(size=(6, 6)) + 1j * rng.normal(size=(6, 6))
    bound = robust.mu_upper(full)[0]
    assert max(abs(np.linalg.eigvals(full))) <= bound <= np.linalg.norm(full, 2) * (1 + 1e-9)


def test_lti_helpers_against_scipy_and_control() -> None:
    s = tf_ss([2.0, 3.0], [1.0, 4.0, 13.0])
    ad, bd, cd, dd, _ = cont2discrete((s.a, s.b, s.c, s.d), 0.01, "bilinear")
    w = np.array([0.3, 3.0, 30.0])
    assert np.allclose(tustin(s, 0.01).freqresp(w), SS(ad, bd, cd, dd, 0.01).freqresp(w))
    back = analysis.inverse_tustin(tustin(s, 0.01))
    assert np.allclose(back.freqresp(w), s.freqresp(w))
    # lower LFT with u = K y equals positive feedback of a plant [z; y] = P [w; u]
    g = tf_ss([1.0], [1.0, 1.0])
    p = SS(g.a, np.hstack([g.b, g.b]), np.vstack([g.c, g.c]), np.zeros((2, 2)))
    k = SS(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[-3.0]]))
    cl = lft_lower(p, k, 1, 1)
    ref = ct.feedback(ct.tf([1], [1, 1]), ct.tf([3], [1]))
    assert np.allclose(cl.freqresp(w)[:, 0, 0], ref(1j * w))


def test_short_synthesis_runs_end_to_end(tmp_path: Path, wing) -> None:
    """A reduced problem (coarse μ grid, coarse γ search, low order): the whole path runs
    and its output is a valid, stable design file."""
    rep = synthesize(
        wing, ts_s=TS, gamma_margin=1.2, max_order=14, mu_grid=np.logspace(0, 3, 12), name="short"
    )
    out = tmp_path / "short_inner_loop.json"
    rep.design.save(out)
    again = load_design(str(out), TS)
    assert again.order == rep.summary["order_reduced"] <= 14
    assert rep.summary["discrete_loop_stable"]
    assert rep.summary["gamma"] >= rep.summary["gamma_min_found"]
    assert rep.summary["gamma_recomputed_full_order"] <= rep.summary["gamma"] * 1.0001
    doc = json.loads(out.read_text())
    assert doc["metadata"]["plant_sha256"] == wing.digest()


def test_design_verb_is_registered(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["design", "--help"])
    assert exc.value.code == 0
    assert "--out" in capsys.readouterr().out
