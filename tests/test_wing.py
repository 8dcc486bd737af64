"""The stand-in wing (Eq. 7): modes, signs, gust baseline, delay, loaders."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from sewt.errors import UserError
from sewt.host.wing import INPUTS, OUTPUTS, WingPlant, load_wing
from sewt.host.wing.model import WingModel

HZ = 2 * math.pi


@pytest.fixture(scope="module")
def wing() -> WingModel:
    return load_wing()


def test_gust_response_peaks_at_the_first_bending_mode(wing: WingModel) -> None:
    f = np.linspace(3.0, 20.0, 1701)
    g = np.abs(wing.freqresp(HZ * f)[:, OUTPUTS.index("mx_wt_nm"), INPUTS.index("gust_m_s")])
    assert f[np.argmax(g)] == pytest.approx(8.5, abs=0.25)
    # a resonance, not a plateau: well above the quasi-static gust moment
    assert g.max() > 2.5 * abs(wing.dc_gain()[0, 4])


def test_modes_ordered_and_lightly_damped(wing: WingModel) -> None:
    ev = np.linalg.eigvals(wing.a)
    osc = sorted((abs(e) / HZ, -e.real / abs(e)) for e in ev if e.imag > 1.0)
    freqs = [f for f, _ in osc]
    assert len(osc) == 3
    assert freqs[0] == pytest.approx(8.5, abs=0.5)  # first bending
    assert freqs[1] > 2 * freqs[0] and freqs[2] > freqs[1]  # second bending, torsion above
    assert all(0.01 <= z <= 0.15 for _, z in osc)  # 2 % structural + aerodynamic damping
    for m in wing.params.structure.modes:
        assert 0.01 <= m.damping_ratio <= 0.03


def test_flap_and_gust_signs(wing: WingModel) -> None:
    dc = wing.dc_gain()
    mx = dc[OUTPUTS.index("mx_wt_nm")]
    # δ > 0 (trailing edge down) = more lift on the right wing = rolls left: M_x,WT < 0
    assert np.all(mx[:4] < 0)
    assert np.all(dc[OUTPUTS.index("m_wr_x_nm"), :4] > 0)  # root bending up
    assert np.all(np.diff(mx[:4]) < 0)  # outboard flaps have the longer arm
    assert np.mean(mx[:4]) == pytest.approx(-20.0, abs=3.0)
    # updraft: positive lift, negative roll moment (paper §6)
    assert mx[4] < 0
    # scenario 1 sizing: ~13 N·m with the 1 : 1 : ½ : ½ allocation needs 12–14° inboard
    alloc = np.array([1.0, 1.0, 0.5, 0.5])
    inner_deg = math.degrees(13.0 / abs(mx[:4] @ alloc))
    assert 12.0 <= inner_deg <= 14.0


def test_accelerometers_separate_bending_and_torsion(wing: WingModel) -> None:
    f_tors = max(abs(e) for e in np.linalg.eigvals(wing.a) if e.imag > 1.0) / HZ
    g = wing.freqresp(HZ * np.array([8.5, f_tors]))[:, 1:5, 3]  # flap 4 → acc1..4
    bend, tors = g
    # first bending: leading and trailing edge move together
    assert abs(bend[2] - bend[3]) < 0.1 * abs(bend[2] + bend[3])
    # torsion: the tip pair differs strongly (LE vs TE out of phase relative to bending)
    assert abs(tors[2] - tors[3]) > 0.5 * abs(tors[2] + tors[3])


def test_open_loop_harmonic_gust_baseline(wing: WingModel) -> None:
    plant = WingPlant(wing, 1.0 / 3000.0)
    amp = wing.gust_amplitude_m_s
    n = 3000 * 6
    mx = np.array([plant.step(np.zeros(4), amp * math.sin(HZ * 8.5 * k / 3000.0)).mx_wt_nm
                   for k in range(n)])
    steady = mx[-3000 * 2:]
    expected = abs(wing.freqresp(np.array([HZ * 8.5]))[0, 0, 4]) * amp
    assert (steady.max() - steady.min()) / 2 == pytest.approx(expected, rel=0.03)
    assert expected > 5.0  # clearly visible against the 13 N·m of a full-stick roll


def test_exact_transport_delay_in_the_discrete_plant(wing: WingModel) -> None:
    plant = WingPlant(wing, 1.0 / 3000.0)
    assert plant.delay_samples == round(wing.delay_s * 3000) == 6
    out = [plant.step(np.array([0.1, 0.0, 0.0, 0.0]), 0.0).mx_wt_nm for _ in range(3000)]
    assert out[:6] == [0.0] * 6  # the flap has not moved yet
    assert out[6] != 0.0  # the sample after the delay it has
    assert out[-1] == pytest.approx(0.1 * load_wing().dc_gain()[0, 0], rel=0.02)  # lift up: < 0
    plant.reset()
    assert plant.step(np.zeros(4), 0.0).mx_wt_nm == 0.0


def test_plant_rejects_slow_rates(wing: WingModel) -> None:
    with pytest.raises(UserError, match="3 kHz"):
        WingPlant(wing, 1.0 / 1000.0)


def _save(path: Path, wing: WingModel, **override: object) -> None:
    rng = np.random.default_rng(3)
    pi, po = rng.permutation(5), rng.permutation(7)
    doc = {"A": wing.a, "B": wing.b[:, pi], "C": wing.c[po, :], "D": wing.d[np.ix_(po, pi)],
           "input_names": np.array(INPUTS)[pi], "output_names": np.array(OUTPUTS)[po],
           "delay_s": wing.delay_s}
    doc.update(override)
    doc = {k: v for k, v in doc.items() if v is not None}
    if path.suffix == ".mat":
        scipy.io.savemat(path, doc)
    else:
        np.savez(path, **doc)


@pytest.mark.parametrize("suffix", [".npz", ".mat"])
def test_user_model_round_trip(tmp_path: Path, wing: WingModel, suffix: str) -> None:
    path = tmp_path / f"my_wing{suffix}"
    _save(path, wing)
    mine = load_wing(path)
    w = HZ * np.array([1.0, 8.5, 30.0])
    assert np.allclose(mine.freqresp(w), wing.freqresp(w))
    assert mine.delay_s == wing.delay_s
    assert mine.inputs == INPUTS and mine.outputs == OUTPUTS


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ({"A": None}, "missing array 'A'"),
        ({"input_names": np.array(["a", "b", "c", "d", "e"])}, "input_names must be"),
        ({"output_names": np.array([*OUTPUTS[:6], "m_wr_z_nm"])}, "output_names must be"),
        ({"B": np.zeros((3, 5))}, "'B' has shape"),
        ({"delay_s": 0.5}, "delay_s"),
    ],
)
def test_user_model_errors_name_file_and_expectation(
    tmp_path: Path, wing: WingModel, override: dict, message: str
) -> None:
    path = tmp_path / "bad.npz"
    _save(path, wing, **override)
    with pytest.raises(UserError, match=message) as exc:
        load_wing(path)
    assert str(path) in str(exc.value)


def test_user_model_must_be_stable(tmp_path: Path, wing: WingModel) -> None:
    path = tmp_path / "unstable.npz"
    _save(path, wing, A=wing.a + 1e3 * np.eye(wing.n_states))
    with pytest.raises(UserError, match="not stable"):
        load_wing(path)


def test_parameter_file_errors(tmp_path: Path) -> None:
    text = Path(load_wing().source).read_text().replace("velocity_m_s = 30.0",
                                                        "velocity_m_s = -30.0")
    bad = tmp_path / "wing.toml"
    bad.write_text(text)
    with pytest.raises(UserError, match=r"wing.toml: flow.velocity_m_s"):
        load_wing(bad)
    with pytest.raises(UserError, match=r"must be a \.toml"):
        load_wing(tmp_path / "wing.json")


def test_digest_tracks_the_model(wing: WingModel, tmp_path: Path) -> None:
    other = WingModel(wing.a, wing.b, wing.c, wing.d, wing.delay_s * 1.5, "x")
    assert wing.digest() == load_wing().digest() != other.digest()
    assert wing.perturbed(0.9).digest() != wing.digest() != wing.perturbed(1.0, 0.003).digest()
    text = Path(wing.source).read_text().replace("cl_delta_per_rad = 1.65",
                                                 "cl_delta_per_rad = 1.6")
    changed = tmp_path / "w.toml"
    changed.write_text(text)
    assert load_wing(changed).digest() != wing.digest()
    changed.write_text(Path(wing.source).read_text() + "\n# only a comment\n")
    assert load_wing(changed).digest() == wing.digest()  # the parameters, not the bytes
