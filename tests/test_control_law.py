"""The outer loop as a pilot meets it (issue 11 item 1) and engagement (issue 10 item 1):
the generated library in the SIL loop with the stand-in wing, and the chained model alone."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from sewt.codegen.chain import build_definitions
from sewt.codegen.config import DEG, Config, InnerLoop
from sewt.codegen.synthesis import closed_loop as cl
from sewt.host.sil import runner, scenarios, session
from sewt.host.wing import load_wing

LIMIT_DEG_S = 15.0


@pytest.fixture(scope="module")
def instances(tmp_path_factory: pytest.TempPathFactory):
    return runner.library_instances(Config(), tmp_path_factory.mktemp("lawbuild"))


def _segments(segs: list[tuple[float, float, float]]) -> Callable[[float], float]:
    """Stick segments (start s, end s, °/s) after the engagement fade-in (T0 = 3 s)."""
    return lambda t: next((r for a, b, r in segs if T0 + a <= t < T0 + b), 0.0) * DEG


T0 = scenarios.MANEUVER_START_S
PROFILES = {
    # −15 → +15 °/s in one step, inside the RCAH range (issue 11: p_ref 30.9, p 33.3 before)
    "reversal": _segments([(0, 2, -15), (2, 4, 15)]),
    # the same at a hand's 60 °/s² slew
    "reversal_slewed": scenarios._slewed([(T0, T0 + 2, -15), (T0 + 2, T0 + 4, 15)], 16.0, 60.0),
    # fast reversals inside the RCAH range: full stick flipped every 0.3 s and every 1 s
    "fast_reversal_0.3s": _segments([(0.3 * i, 0.3 * (i + 1), 15 if i % 2 else -15)
                                     for i in range(10)]),
    "fast_reversal_1s": _segments([(i, i + 1, 15 if i % 2 else -15) for i in range(6)]),
    "half_stick": _segments([(0, 3, 7.5)]),
    "beyond_the_limit": _segments([(0, 3, 40)]),  # the stick limit clamps 40 °/s
    # into attitude mode (60°) and back through the blend band with full opposite stick
    "through_attitude_mode": _segments([(0, 5, 15), (5, 11, -15)]),
}


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_rate_limit_holds_for_every_stick_profile(instances, name: str) -> None:
    sc = scenarios.Scenario(1, name, 16.0, PROFILES[name], scenarios._zero, scenarios._on,
                            scenarios._on)
    tr = runner.run(Config(), load_wing(), sc, instances)
    p_ref = np.abs(tr["phi_dot_ref_rad_s"])
    assert p_ref.max() <= LIMIT_DEG_S * DEG  # exactly, no tolerance
    assert np.abs(tr["p_rad_s"]).max() <= 1.1 * LIMIT_DEG_S * DEG
    assert np.abs(tr["phi_rad"]).max() <= 61.0 * DEG


@pytest.mark.slow
def test_scenario1_acceptance_catches_the_limit_cycle_it_is_named_for(instances,
                                                                       tmp_path) -> None:
    """Issue 11: the first wave's design (H∞ `robust`, outer loop (s + 1)³) with the flaps
    ×1.7 limit-cycled at ±15° in `sewt sil 1 --wing`. The real SIL flies it again: scenario
    1's acceptance must fail on the limit cycle (and the rate), the linear loop of `sewt
    analyze` must call the same wing unstable, and the shipped default flies it accepted."""
    text = (Path(__file__).parents[1] / "host" / "wing" / "wing_default.toml").read_text()
    assert "cl_delta_per_rad = 1.65\n" in text
    (tmp_path / "strong.toml").write_text(text.replace("cl_delta_per_rad = 1.65\n",
                                                       f"cl_delta_per_rad = {1.65 * 1.7!r}\n"))
    strong = load_wing(str(tmp_path / "strong.toml"))
    old = Config(inner_loop=InnerLoop(design_file="robust"))
    res = session.run(old, 1, strong, runner.library_instances(old, tmp_path))
    assert res.metrics["limit_cycle"] >= 10.0 and res.metrics["no_limit_cycle"] is False
    assert res.metrics["p_max_deg_s"] > 1.1 * LIMIT_DEG_S and not res.accepted
    lw = cl.lift_wing(strong, old.timing.ts_s)
    assert cl.close(cl.linearize_chain(build_definitions(old)), lw).spectral_radius() > 1.0
    new = session.run(Config(), 1, strong, instances)
    assert new.accepted and new.metrics["limit_cycle"] < 0.5
    assert cl.close(cl.linearize_chain(build_definitions(Config())), lw).spectral_radius() < 1.0


def _random_profile(rng: np.random.Generator) -> Callable[[float], float]:
    """12 s of stick: segments of 0.05–7 s at full, neutral or any rate within ±25 °/s
    (beyond the limit too), stepped or moved at a random hand's slew (30–300 °/s²)."""
    t, segs = 0.0, []
    while t < 12.0:
        d = float(rng.choice([0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 3.0, 5.0])) * rng.uniform(0.5, 1.5)
        segs.append((T0 + t, T0 + t + d, float(rng.choice([-15.0, 15.0, 0.0,
                                                           rng.uniform(-25.0, 25.0)]))))
        t += d
    if rng.uniform() < 0.5:
        return scenarios._slewed(segs, T0 + 15.0, rng.uniform(30.0, 300.0))
    return lambda tt: next((r for a, b, r in segs if a <= tt < b), 0.0) * DEG


@pytest.mark.slow
def test_rate_limit_holds_for_random_stick_profiles(instances) -> None:
    """Issue 11's bounds over profiles nobody chose (fixed seed, so a failure reproduces):
    p_ref never above the stick limit, p within 1.1 × it, Φ within the bank limit + 1°.
    240 such profiles measured: p_ref ≤ 14.9999999, p ≤ 15.24 °/s, |Φ| ≤ 60.66°."""
    rng = np.random.default_rng(11)
    for i in range(24):
        sc = scenarios.Scenario(1, f"random {i}", 18.0, _random_profile(rng), scenarios._zero,
                                scenarios._on, scenarios._on)
        tr = runner.run(Config(), load_wing(), sc, instances)
        assert np.abs(tr["phi_dot_ref_rad_s"]).max() <= LIMIT_DEG_S * DEG, i
        assert np.abs(tr["p_rad_s"]).max() <= 1.1 * LIMIT_DEG_S * DEG, i
        assert np.abs(tr["phi_rad"]).max() <= 61.0 * DEG, i


@pytest.fixture(scope="module")
def full_stick(instances) -> runner.Trace:
    return session.run(Config(), 1, load_wing(), instances).trace


def test_rcah_to_attitude_switch_is_continuous(full_stick: runner.Trace) -> None:
    """Issue 11: around 35° the rate dipped and rebounded (15 → 3 → 12 °/s) and the moment
    spiked to −11 N·m. Through the switch (Φ from 30° to 45°) p_ref now stays at the limit
    and the moment at its small steady value; every signal moves by a bounded step."""
    tr, cfg = full_stick, Config()
    phi = tr["phi_rad"] / DEG
    window = (phi >= 30.0) & (phi <= 45.0) & (tr.t_s < 10.0)
    assert window.sum() > 500  # the switch is in the window (≈ 1 s at 15 °/s)
    assert tr["attitude_weight"][window].min() == 0.0
    assert tr["attitude_weight"][window].max() == 1.0
    p_ref = tr["phi_dot_ref_rad_s"][window] / DEG
    assert p_ref.min() >= 14.9  # no dip
    assert np.abs(tr["p_rad_s"][window] / DEG - LIMIT_DEG_S).max() <= 0.5
    mx = tr["mx_cmd_wt_nm"][window]
    assert np.abs(mx).max() <= 1.5  # no moment spike
    assert np.abs(np.diff(mx)).max() <= 0.01  # N·m per step
    # Φ_cmd is Lipschitz in Φ across the blend band: a jump would break this bound
    band = (cfg.pilot.bank_limit_deg - cfg.pilot.rcah_limit_deg) / cfg.pilot.blend_band_deg
    d_cmd = np.abs(np.diff(tr["phi_cmd_rad"][window])) / DEG
    d_phi = np.abs(np.diff(phi[window]))
    assert np.all(d_cmd <= (band + 1.0) * d_phi + LIMIT_DEG_S * cfg.timing.ts_s + 1e-9)


def test_released_stick_returns_to_the_rcah_limit_and_holds(full_stick: runner.Trace) -> None:
    tr = full_stick
    late = tr.t_s >= 20.0
    assert np.abs(tr["phi_rad"][late] / DEG - 35.0).max() <= 0.5
    assert np.abs(tr["phi_dot_ref_rad_s"][tr.t_s >= 14.0]).max() <= LIMIT_DEG_S * DEG


def _model_columns(model, n: int, **cols: np.ndarray | float) -> np.ndarray:
    u = np.zeros((n, len(model.inputs)))
    for name, value in cols.items():
        u[:, model.inputs.index(name)] = value
    return u


def test_chained_model_tracks_while_not_engaged_and_engages_from_neutral(default_lib) -> None:
    """Issue 10: 20 s not engaged with a biased balance, noisy accelerometers and the stick
    deflected; no state runs open loop, and the first engaged step commands neutral flaps."""
    model = default_lib.instance("model")
    rng = np.random.default_rng(7)
    n = 20_000
    off = _model_columns(model, n, stick_roll_rate_rad_s=15 * DEG, ctrl_enable=0.0,
                         gla_enable=1.0, balance_mx_raw=200.0 + rng.normal(0, 50, n),
                         acc1_raw=rng.normal(0, 2000, n), acc3_raw=rng.normal(300, 2000, n))
    y_off, x_off = model.run_with_states(off)
    out, states = model.outputs, model.states
    assert np.all(y_off[:, :4] == 0.0)  # flaps neutral
    for name in ("error_controller_integrator_rad_s2", "roll_sim_phi_rad", "roll_sim_p_rad_s",
                 "reference_model_phi_ref_rad", "pilot_command_phi_cmd_int_rad",
                 "pilot_command_stick_fade", "inner_loop_ctrl_fade", "inner_loop_gla_fade"):
        assert np.all(x_off[:, states.index(name)] == 0.0), name
    assert np.all(y_off[:, out.index("correction_rad_s2")] == 0.0)
    assert np.all(y_off[:, out.index("mx_cmd_wt_nm")] == 0.0)
    on = off[:2000].copy()
    on[:, model.inputs.index("ctrl_enable")] = 1.0
    y_on = model.run(on)
    flaps = y_on[:, :4]
    assert np.all(flaps[0] == 0.0)  # continuous with neutral
    slew = Config().inner_loop.flap_rate_limit_deg_s * DEG * Config().timing.ts_s
    assert np.abs(np.diff(flaps[:200], axis=0)).max() < 0.5 * slew  # no rate-limited kick
    assert np.abs(flaps).max() > 0.0  # and it did engage


def test_disengaging_resets_so_the_next_engagement_is_clean(default_lib) -> None:
    """After a run that left the integrator somewhere, controller off then on again starts
    from the same clean state as a fresh model (the live case of issue 10)."""
    model = default_lib.instance("model")
    n = 6000
    busy = _model_columns(model, n, stick_roll_rate_rad_s=15 * DEG, ctrl_enable=1.0,
                          gla_enable=1.0, balance_mx_raw=-400.0)
    model.run(busy)
    z = model.states.index("error_controller_integrator_rad_s2")
    assert model.get_state()[z] != 0.0
    model.run(_model_columns(model, 100, ctrl_enable=0.0))  # flaps slew back: ≤ 30 steps
    fresh = default_lib.instance("model").get_state()
    assert np.array_equal(model.get_state(), fresh)
