"""Configuration: paper defaults, TOML overrides, one precise line for every bad input."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest

from sewt.codegen.config import DEG, Config, load_config
from sewt.errors import UserError


def test_defaults_are_the_papers_values() -> None:
    c = Config()
    assert c.pilot.rcah_limit_deg == 35.0
    assert c.pilot.bank_limit_deg == 60.0
    assert c.pilot.stick_rate_limit_deg_s == 15.0
    assert (c.reference.omega0_rad_s, c.reference.zeta) == (2.0, 0.8)
    assert c.inner_loop.flap_limit_deg == 15.0
    assert c.timing.ts_s == 0.001
    assert c.pwm.frequency_hz == 560.0


def test_toml_overrides_one_key_and_keeps_the_rest(write_toml) -> None:
    cfg = load_config(write_toml("[reference]\nomega0_rad_s = 3.0\n"))
    assert cfg.reference.omega0_rad_s == 3.0
    assert cfg.reference.zeta == 0.8


def test_unknown_key_names_file_line_and_key(write_toml) -> None:
    path = write_toml("[pilot]\nrcah_limit_deg = 30\nrate_limit = 3\n")
    with pytest.raises(UserError) as err:
        load_config(path)
    assert str(err.value).startswith(f"{path}:3: unknown key 'pilot.rate_limit'")
    assert "allowed [pilot]: rcah_limit_deg, bank_limit_deg" in str(err.value)


def test_out_of_range_value_names_key_value_and_bound(write_toml) -> None:
    path = write_toml("# comment\n[reference]\nzeta = -0.5\n")
    with pytest.raises(UserError) as err:
        load_config(path)
    msg = str(err.value)
    assert msg.startswith(f"{path}:3: reference.zeta = -0.5: ")
    assert msg.endswith("outside the allowed range 0.001 <= value <= 2")  # the whole range


def test_cross_field_rule_is_explained(write_toml) -> None:
    path = write_toml("[pilot]\nbank_limit_deg = 36\n")
    with pytest.raises(UserError, match="rcah_limit_deg \\+ blend_band_deg must be below"):
        load_config(path)


def test_pwm_range_that_does_not_fit_560_hz_names_the_channel(write_toml) -> None:
    path = write_toml("[pwm]\nneutral_ns = [1500000.0, 760000.0, 760000.0, 760000.0]\n"
                      "max_ns = [2000000.0, 1120000.0, 1120000.0, 1120000.0]\n")
    with pytest.raises(UserError, match=r"flap1: pulse range .* does not fit the 1785714 ns"):
        load_config(path)


def test_engagement_and_reference_keys(write_toml, default_lib) -> None:
    c = Config()
    assert (c.engagement.fade_s, c.engagement.stick_fade_s, c.engagement.gla_fade_s,
            c.engagement.gla_fade_out_s) == (1.0, 3.0, 4.0, 1.0)
    assert c.reference.accel_limit_deg_s2 == 30.0
    assert c.error_controller.ideal_omega_rad_s is None  # W_ref from the design file
    cfg = load_config(write_toml("[engagement]\nfade_s = 0.5\n[error_controller]\n"
                                 "ideal_omega_rad_s = 8.0\n"))
    assert cfg.engagement.fade_s == 0.5 and cfg.error_controller.ideal_omega_rad_s == 8.0
    path = write_toml("[engagement]\n\ngla_fade_s = 0\n")
    with pytest.raises(UserError, match=f"^{path}:3: engagement.gla_fade_s = 0: "):
        load_config(path)
    path = write_toml("[reference]\naccel_limit_deg_s2 = -1\n")
    with pytest.raises(UserError, match=r"reference\.accel_limit_deg_s2 = -1"):
        load_config(path)
    params = {p.name: p.value for p in default_lib.defs.model.params}
    weights = default_lib.defs.design.metadata["weights"]  # the default design's W_ref
    assert params["ideal_omega_rad_s"] == weights["ref_omega_rad_s"] == 40.0
    assert params["ideal_zeta"] == weights["ref_zeta"] == 0.7
    assert params["ref_accel_limit_rad_s2"] == 30.0 * DEG
    assert params["engage_fade_s"] == 1.0 and params["stick_fade_s"] == 3.0


def test_missing_file_and_bad_toml(tmp_path, write_toml) -> None:
    with pytest.raises(UserError, match="config file not found"):
        load_config(tmp_path / "nope.toml")
    with pytest.raises(UserError, match="not valid TOML"):
        load_config(write_toml("[pilot\n"))


def test_degrees_only_at_the_edge(default_lib) -> None:
    params = {p.name: p.value for p in default_lib.defs.model.params}
    assert params["rcah_limit_rad"] == 35.0 * DEG
    assert math.isclose(params["stick_rate_limit_rad_s"], math.radians(15.0))


@pytest.mark.parametrize(
    "content",
    ["[pilot]\nnope = 1\n", "[roll_sim]\njxx_kgm2 = 0\n", None],
    ids=["wrong-key", "out-of-range", "missing-file"],
)
def test_cli_bad_config_is_one_line_exit_2(tmp_path, content) -> None:
    path = tmp_path / "bad.toml"
    if content is not None:
        path.write_text(content)
    res = subprocess.run(
        [sys.executable, "-m", "sewt.host.cli", "generate", "--config", str(path),
         "--out", str(tmp_path / "gen")],
        capture_output=True, text=True, check=False,
    )
    assert res.returncode == 2
    assert res.stdout == ""
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert "Traceback" not in res.stderr
    assert str(path) in lines[0]
