"""D-K iteration (codegen/synthesis/dk.py) on a small known plant: it must lower the robust-
performance μ bound of the H∞ controller it starts from, with stable minimum-phase D fits,
and the μ it reports must be what an independent search finds on the closed loop."""

from __future__ import annotations

from pathlib import Path

import control as ct
import numpy as np
import pytest

from sewt.codegen.synthesis import dk, fit, hinf, robust
from sewt.codegen.synthesis.lti import SS, append, lft_lower, series, tf_ss
from sewt.host.cli import main

OMEGA = np.logspace(-3, 2, 30)
N_UNC = 2


def _named(sys: SS, i: list[str], o: list[str], name: str) -> ct.StateSpace:
    return ct.ss(sys.a, sys.b, sys.c, sys.d, inputs=i, outputs=o, name=name)


def _distillation() -> SS:
    """Skogestad & Postlethwaite's distillation column (§3.7, §8.12): G = [87.8 −86.4;
    108.2 −109.6] / (75 s + 1), multiplicative input uncertainty W_I = (s + 0.2)/(0.5 s + 1)
    on each input, performance W_P = (s/2 + 0.05)/s on the sensitivity (pole moved to 1e-4
    for a stable plant) and 0.05 on each input. Ill-conditioned, so a controller designed
    for nominal performance alone is far from robust performance (μ_RP > 3)."""
    g0 = np.array([[87.8, -86.4], [108.2, -109.6]])
    blocks = [ct.ss(-np.eye(2) / 75, g0 / 75, np.eye(2), np.zeros((2, 2)),
                    inputs=["ut0", "ut1"], outputs=["y0", "y1"], name="G")]
    wi, wp = tf_ss([1.0, 0.2], [0.5, 1.0]), tf_ss([0.5, 0.05], [1.0, 1e-4])
    for i in range(2):
        blocks += [
            _named(wi, [f"wd{i}"], [f"wdu{i}"], f"Wi{i}"),
            ct.summing_junction(inputs=[f"u{i}", f"wdu{i}"], output=f"ut{i}", name=f"si{i}"),
            ct.summing_junction(inputs=[f"y{i}", f"d{i}"], output=f"e{i}", name=f"so{i}"),
            _named(wp, [f"e{i}"], [f"zp{i}"], f"Wp{i}"),
            ct.ss([], [], [], [[-1.0]], inputs=[f"e{i}"], outputs=[f"v{i}"], name=f"m{i}"),
            ct.ss([], [], [], [[1.0]], inputs=[f"u{i}"], outputs=[f"zd{i}"], name=f"zd{i}"),
            ct.ss([], [], [], [[0.05]], inputs=[f"u{i}"], outputs=[f"zu{i}"], name=f"zu{i}"),
        ]
    sys = ct.interconnect(blocks, inplist=["wd0", "wd1", "d0", "d1", "u0", "u1"],
                          outlist=["zd0", "zd1", "zp0", "zp1", "zu0", "zu1", "v0", "v1"],
                          check_unused=False)
    return SS(np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C), np.asarray(sys.D))


@pytest.fixture(scope="module")
def plant() -> SS:
    return _distillation()


@pytest.fixture(scope="module")
def hinf_k(plant: SS) -> hinf.HinfResult:
    """H∞ on the performance channels only (what `--method hinf` does on the wing)."""
    pn = SS(plant.a, plant.b[:, N_UNC:], plant.c[N_UNC:], plant.d[N_UNC:, N_UNC:])
    return hinf.synthesize(pn, 2, 2, OMEGA, margin=1.1)


REPORTED: list[tuple[int, float]] = []  # the progress callback's calls in `result`


@pytest.fixture(scope="module")
def result(plant: SS, hinf_k: hinf.HinfResult) -> dk.DkResult:
    return dk.iterate(plant, 2, 2, N_UNC, iterations=2, margin=1.1, omega=OMEGA,
                      k0=hinf_k.k, gamma_lo=hinf_k.gamma_min / 1.02,
                      on_iteration=lambda it, mu: REPORTED.append((it, mu)))


def test_each_iteration_is_reported_with_its_mu(result: dk.DkResult) -> None:
    """`sewt design --method mu` shows progress per D-K iteration (minutes in all)."""
    done = [(h["iteration"], h["mu_rp_upper"]) for h in result.history if "mu_rp_upper" in h]
    assert REPORTED == done and len(done) >= 2


def _independent_rp(cl: SS, omega: np.ndarray) -> float:
    """robust.rp_upper: Nelder–Mead from D = I, not dk's BFGS."""
    return max(robust.rp_upper(m, N_UNC) for m in cl.freqresp(omega))


def test_dk_lowers_mu_of_the_hinf_controller_it_starts_from(plant, hinf_k, result) -> None:
    cl0 = lft_lower(plant, hinf_k.k, 2, 2)
    grid0 = dk.grid_with_resonances(cl0, OMEGA)
    mu_hinf = _independent_rp(cl0, grid0)
    assert result.history[0]["mu_rp_upper"] == pytest.approx(mu_hinf, rel=0.01)
    assert mu_hinf > 3.0  # the nominal design is far from robust performance here
    cl = lft_lower(plant, result.k, 2, 2)
    assert cl.is_stable()
    assert result.iteration >= 1
    assert result.mu_rp < 0.75 * mu_hinf  # 3.8 → 2.0 measured in two iterations
    # the reported bound is what an independent search finds on the unscaled closed loop
    again = _independent_rp(cl, dk.grid_with_resonances(cl, OMEGA))
    assert again == pytest.approx(result.mu_rp, rel=0.01)
    assert all(0 <= o <= dk.MAX_D_ORDER for o in result.d_orders)


def test_mu_is_below_the_k_steps_scaled_norm(result) -> None:
    """μ ≤ ‖D M D⁻¹‖∞ for the D of the K-step: fails if D P D⁻¹ were built wrongly (e.g.
    D⁻¹ on the wrong side) or the K-step's norm were not the recomputed one."""
    steps = [e for e in result.history if e["iteration"] and "gamma_scaled" in e]
    assert steps
    for e in steps:
        assert e["mu_rp_upper"] <= e["gamma_scaled"] * (1 + 1e-6)


def test_fitted_scales_are_stable_minimum_phase_and_keep_the_peak(plant, hinf_k) -> None:
    cl = lft_lower(plant, hinf_k.k, 2, 2)
    grid = dk.grid_with_resonances(cl, OMEGA)
    g = cl.freqresp(grid)
    mus, logd = dk.d_step(g, N_UNC)
    fits, sc, _ = dk.fit_scales(grid, g, mus, logd, N_UNC)
    for f in fits:
        assert 0 <= f.order <= dk.MAX_D_ORDER
        assert f.ss.is_stable() and fit.invert(f.ss).is_stable()  # D and D⁻¹ stable
        assert np.all(np.abs(f.ss.poles()) <= OMEGA[-1] * 10 * (1 + 1e-9))  # no far corners
    assert sc.max() <= (1 + dk.FIT_TOL) * mus.max()
    # the state-space scaled plant closed with the same K has that peak as its H∞ norm
    # (AB13DD between and beyond the grid points too)
    ps = dk.scaled_plant(plant, [f.ss for f in fits], 2, 2)
    assert hinf.hinf_norm(lft_lower(ps, hinf_k.k, 2, 2)) == pytest.approx(sc.max(), rel=0.02)


def test_d_scales_is_the_rp_bound_on_known_matrices() -> None:
    rng = np.random.default_rng(3)
    # Δ = diag(δ1, δ2, Δ_perf 2×2): M = S diag(a1, a2, B) S⁻¹ with S = diag(s1, s2, I)
    # has μ = max(|a1|, |a2|, σ̄(B)) and the D-scaled bound is exact
    b = rng.normal(size=(2, 2)) + 1j * rng.normal(size=(2, 2))
    a = np.array([2.5 + 1j, -0.3j])
    m0 = np.zeros((4, 4), dtype=complex)
    m0[0, 0], m0[1, 1], m0[2:, 2:] = a[0], a[1], b
    m0[0, 2:] = 1e-9  # keep it a single connected matrix
    s = np.diag([30.0, 0.02, 1.0, 1.0])
    m = s @ m0 @ np.linalg.inv(s)
    mu, _ = dk.d_scales(m, 2, np.zeros(2))
    assert mu == pytest.approx(max(abs(a[0]), abs(a[1]), np.linalg.norm(b, 2)), rel=1e-4)
    assert robust.rp_lower(m, 2) == pytest.approx(mu, rel=1e-4)  # exact: both bounds meet
    for _ in range(5):  # general matrices: the same bound as Nelder–Mead, never above σ̄
        full = rng.normal(size=(5, 4)) + 1j * rng.normal(size=(5, 4))
        mu, x = dk.d_scales(full, 2, np.zeros(2))
        assert mu <= np.linalg.norm(full, 2) * (1 + 1e-9)
        assert mu == pytest.approx(robust.rp_upper(full, 2), rel=2e-3)
        assert mu == pytest.approx(dk.scaled_sigma(full[None], np.exp(x)[None], 2)[0],
                                   rel=1e-9)
        lower = robust.rp_lower(full, 2)
        assert 0 < lower <= mu * (1 + 1e-9)


def test_lower_bound_meets_the_upper_one_at_the_dk_peak(plant, result) -> None:
    """At the D-K controller's peak the perturbation built from the D-scaled singular vectors
    reaches the upper bound (here μ is exact: no conservatism in the reported figure)."""
    cl = lft_lower(plant, result.k, 2, 2)
    m = cl.freqresp(np.array([result.mu_rp_frequency_rad_s]))[0]
    upper, _ = dk.d_scales(m, N_UNC, np.zeros(N_UNC))
    lower = robust.rp_lower(m, N_UNC, starts=2)
    assert lower <= upper * (1 + 1e-9)
    assert lower >= 0.95 * upper


def test_scaled_plant_is_d_p_d_inverse(plant) -> None:
    """The minimal balanced D P D⁻¹ has the frequency response diag(D, I) P diag(D⁻¹, I)."""
    scales = [tf_ss([1.0, 3.0], [1.0, 0.3]), tf_ss([2.0, 1.0, 4.0], [1.0, 5.0, 40.0])]
    ps = dk.scaled_plant(plant, scales, 2, 2)
    w = np.logspace(-3, 3, 25)
    got = ps.freqresp(w)
    p = plant.freqresp(w)
    d = np.array([[s.freqresp(np.array([x]))[0, 0, 0] for s in scales] for x in w])
    left = np.ones((len(w), p.shape[1]), dtype=complex)
    right = np.ones((len(w), p.shape[2]), dtype=complex)
    left[:, :2], right[:, :2] = d, 1 / d
    want = left[:, :, None] * p * right[:, None, :]
    assert np.max(np.abs(got - want)) < 1e-6 * np.max(np.abs(want))
    raw = series(series(append(*[fit.invert(s) for s in scales], dk.identity(4)), plant),
                 append(*scales, dk.identity(6)))
    assert ps.n <= raw.n


def test_grid_with_resonances_adds_a_lightly_damped_mode() -> None:
    sys = tf_ss([1.0], [1.0, 2 * 0.01 * 37.0, 37.0**2])
    grid = dk.grid_with_resonances(sys, np.logspace(-1, 3, 20))
    wd = 37.0 * np.sqrt(1 - 0.01**2)
    assert np.min(np.abs(grid - wd)) < 1e-9 and np.all(np.diff(grid) > 0)


@pytest.mark.parametrize("argv", [["--method", "structured", "--weights", "free"],
                                  ["--method", "hinf", "--dk-start", "identity"]])
def test_weights_and_dk_start_flags_are_refused_elsewhere(argv: list[str], tmp_path: Path,
                                                         monkeypatch, capsys) -> None:
    monkeypatch.chdir(tmp_path)
    code = main(["design", *argv, "--out", str(tmp_path / "x.json")])
    assert code == 2
    assert argv[2] in capsys.readouterr().err
    assert not (tmp_path / "x.json").exists()
