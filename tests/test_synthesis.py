"""Inner-loop synthesis: the shipped robust design is checked, a short synthesis runs."""

from __future__ import annotations

import json
import math
from pathlib import Path

import control as ct
import numpy as np
import pytest
from scipy.signal import cont2discrete
from slycot.exceptions import SlycotArithmeticError

from sewt.codegen.design_file import load_design
from sewt.codegen.synthesis import analysis, dk, fit, free_allocation, hinf, robust
from sewt.codegen.synthesis import generalized_plant as gp
from sewt.codegen.synthesis.lti import SS, lft_lower, series, tf_ss, tustin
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


def test_controller_at_propagates_programming_errors(plant) -> None:
    """Only SLICOT's 'no controller at this γ' means infeasible; a bad call must raise."""
    pn = nominal_plant(plant)
    with pytest.raises(Exception) as exc:
        hinf.controller_at(pn, pn.shape[0], plant.ncon, 10.0)  # more measurements than outputs
    assert not isinstance(exc.value, SlycotArithmeticError)


def test_magnitude_fit_recovers_a_known_minimum_phase_filter() -> None:
    truth = series(tf_ss([1.0, 3.0], [1.0, 30.0]), tf_ss([1.0, 2.0, 400.0], [1.0, 20.0, 100.0]))
    w = np.logspace(-1, 3, 80)
    mag = np.abs(truth.freqresp(w)[:, 0, 0])
    f = fit.fit_magnitude(w, mag, 3)
    assert f.rms_log_error < 0.02
    got = f.ss.freqresp(w)[:, 0, 0]
    assert np.max(np.abs(np.log(np.abs(got) / mag))) < 0.05
    assert f.ss.is_stable() and fit.invert(f.ss).is_stable()  # minimum phase: D⁻¹ stable
    assert fit.fit_auto(w, np.full_like(w, 2.5)).order == 0


def test_dk_iteration_on_a_small_problem_lowers_mu() -> None:
    """One SISO loop, multiplicative input uncertainty (one δ) and a sensitivity objective:
    D-K with fitted dynamic D gives a robust-performance bound no worse than the first
    (D = 1) H∞ step, the bound is valid (recomputed here on the closed loop), K stabilises."""
    def named(sys: SS, i: str, o: str) -> ct.StateSpace:
        return ct.ss(sys.a, sys.b, sys.c, sys.d, inputs=[i], outputs=[o], name=f"{i}_{o}")

    blocks = [
        named(tf_ss([2.0], [1.0, 1.0]), "ut", "yg"),                # plant
        named(tf_ss([1.0, 0.4], [0.02, 1.0]), "wd", "wdu"),          # 40 % → 5000 % at HF
        named(tf_ss([0.5, 1.0], [1.0, 0.01]), "e", "zs"),            # sensitivity weight
        ct.summing_junction(inputs=["u", "wdu"], output="ut", name="in"),
        ct.summing_junction(inputs=["yg", "d"], output="e", name="out"),
        ct.ss([], [], [], [[-1.0]], inputs=["e"], outputs=["y"], name="meas"),
        ct.ss([], [], [], [[1.0]], inputs=["u"], outputs=["zd"], name="zdelta"),
    ]
    sys = ct.interconnect(blocks, inplist=["wd", "d", "u"], outlist=["zd", "zs", "y"],
                          check_unused=False)
    p = SS(np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C), np.asarray(sys.D))
    omega = np.logspace(-2, 3, 40)
    res = dk.iterate(p, 1, 1, 1, iterations=2, omega=omega)
    cl = lft_lower(p, res.k, 1, 1)
    assert cl.is_stable()
    first = res.history[0]["mu_rp_upper"]
    assert res.mu_rp <= first
    again = max(robust.rp_upper(m, 1) for m in cl.freqresp(omega))
    assert again == pytest.approx(res.mu_rp, rel=0.02)
    assert all(0 <= o <= dk.MAX_D_ORDER for o in res.d_orders)


def test_free_allocation_plant_has_no_allocation_and_relative_gla_weights(wing) -> None:
    """Four flap commands straight from the controller; the wing-root weights are the
    inverse of target × the wing's own gust response (within the fit's accuracy)."""
    w = free_allocation.FreeWeights()
    g = free_allocation.build(wing, w)
    assert g.ncon == 4 and np.array_equal(g.alloc, np.eye(4))
    omega = 2 * np.pi * np.logspace(np.log10(0.5), np.log10(20.0), 30)
    open_loop = np.abs(wing.freqresp(omega)[:, 5, 4])
    wp = np.abs(free_allocation.w_perf(w, wing, bending=True).freqresp(omega)[:, 0, 0])
    product = wp * free_allocation.perf_target(w, omega, True) * open_loop * w.gust_m_s
    assert np.max(np.abs(np.log(product))) < 0.15
    # inner flaps expensive at the first mode, outer ones cheap: GLA goes outboard
    mode = np.array([w.perf_omega_rad_s])
    inner = abs(free_allocation.w_flap(w, True).freqresp(mode)[0, 0, 0])
    outer = abs(free_allocation.w_flap(w, False).freqresp(mode)[0, 0, 0])
    assert inner / outer > 50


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
