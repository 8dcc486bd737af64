"""Campaign specs: expansion into cases, content hashes, and one-line errors for bad specs."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from sewt.errors import UserError
from sewt.host.campaign import spec
from sewt.host.campaign.report import to_toml
from sewt.host.wing.params import load_params

ROOT = Path(__file__).resolve().parent.parent

GRID = """\
[campaign]
scenario = 3

[fixed]
"scenario.duration" = 7.0

[[vary]]
key = "scenario.frequency_hz"
range = [2.0, 8.0, 4]

[[vary]]
key = "wing.flow.velocity_m_s"
values = [25, 30.0]
"""


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "spec.toml"
    p.write_text(text)
    return p


def error(tmp_path: Path, text: str) -> str:
    with pytest.raises(UserError) as exc:
        spec.load(write(tmp_path, text))
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


def test_grid_is_the_product_first_key_slowest(tmp_path: Path) -> None:
    s = spec.load(write(tmp_path, GRID))
    got = [(t["params"]["scenario.frequency_hz"], t["params"]["wing.flow.velocity_m_s"])
           for t in s.tasks]
    assert got == [(f, v) for f in (2.0, 4.0, 6.0, 8.0) for v in (25.0, 30.0)]
    assert [t["case"] for t in s.tasks] == list(range(8))
    assert all(t["scenario_args"]["duration"] == 7.0 for t in s.tasks)
    assert {t["wing"]["flow"]["velocity_m_s"] for t in s.tasks} == {25.0, 30.0}
    assert len({t["case_hash"] for t in s.tasks}) == 8


def test_case_hash_is_the_content_not_the_spelling(tmp_path: Path) -> None:
    a = spec.load(write(tmp_path, GRID)).tasks
    # the same cases, other order and spelling (values instead of range): same hashes
    other = GRID.replace("range = [2.0, 8.0, 4]", "values = [8, 6, 4, 2]")
    b = spec.load(write(tmp_path, other)).tasks
    assert {t["case_hash"] for t in a} == {t["case_hash"] for t in b}
    # another fixed value is another case
    c = spec.load(write(tmp_path, GRID.replace("= 7.0", "= 8.0"))).tasks
    assert not {t["case_hash"] for t in a} & {t["case_hash"] for t in c}


def test_monte_carlo_is_seeded_and_bounded(tmp_path: Path) -> None:
    text = """\
[campaign]
scenario = 3
samples = 200
seed = 5

[[vary]]
key = "wing.flaps.cl_delta_per_rad"
distribution = "normal"
mean = 1.65
std = 0.5
bounds = [1.4, 1.9]

[[vary]]
key = "wing.structure.modes.bending1.frequency_hz"
distribution = "uniform"
bounds = [8.0, 9.0]
"""
    a = spec.load(write(tmp_path, text)).tasks
    b = spec.load(write(tmp_path, text)).tasks
    assert [t["case_hash"] for t in a] == [t["case_hash"] for t in b]
    cl = [t["params"]["wing.flaps.cl_delta_per_rad"] for t in a]
    fb = [t["wing"]["structure"]["modes"][0]["frequency_hz"] for t in a]
    assert len(a) == 200 and min(cl) >= 1.4 and max(cl) <= 1.9 and len(set(cl)) == 200
    assert 8.0 <= min(fb) and max(fb) <= 9.0
    c = spec.load(write(tmp_path, text.replace("seed = 5", "seed = 6"))).tasks
    assert [t["case_hash"] for t in a] != [t["case_hash"] for t in c]


@pytest.mark.parametrize(("text", "expected"), [
    ("[campaign]\nscenario = 9\n", ":2: campaign.scenario = 9: expected a scenario number"),
    ("[campaign]\nscenario = 3\nworkers = 2\n", ":3: campaign.workers: unknown key"),
    ("[campaign]\nscenario = 3\n[vary]\nkey = 1\n", "'vary' must be an array of tables"),
    ("[campaign]\nscenario = 3\n\n[[vary]]\nkey = \"wing.flow.speed_m_s\"\nvalues = [1.0]\n",
     ":5: wing.flow.speed_m_s: no key 'speed_m_s'; allowed: velocity_m_s, density_kg_m3"),
    ("[campaign]\nscenario = 3\n\n[[vary]]\nkey = \"scenario.stick_hz\"\nvalues = [1.0]\n",
     ":5: scenario.stick_hz: scenario 3 has no argument 'stick_hz'; allowed: "
     "scenario.amplitude_m_s, scenario.frequency_hz"),
    ("[campaign]\nscenario = 3\n\n[[vary]]\nkey = \"flow.velocity_m_s\"\nvalues = [1.0]\n",
     ":5: 'flow.velocity_m_s': unknown parameter; allowed: config.<section>.<key>"),
    ("[campaign]\nscenario = 3\n\n[[vary]]\nkey = \"config.inner_loop.design_file\"\n"
     "values = [1.0]\n", ":5: config.inner_loop.design_file: is str 'structured', not a number"),
    ("[campaign]\nscenario = 3\n\n[[vary]]\nkey = \"wing.flow\"\nvalues = [1.0]\n",
     ":5: wing.flow: is a table, not a number; allowed below it: velocity_m_s"),
    ("[campaign]\nscenario = 3\n\n[[vary]]\nkey = \"scenario.frequency_hz\"\n"
     "range = [1.0, 2.0]\n", ":6: vary scenario.frequency_hz: range must be [lo, hi, n]"),
    ("[campaign]\nscenario = 3\n\n[[vary]]\nkey = \"scenario.frequency_hz\"\n"
     "values = [1.0]\nrange = [1.0, 2.0, 3]\n", ":5: vary scenario.frequency_hz: give "
     "exactly one of"),
    ("[campaign]\nscenario = 3\n\n[[vary]]\nkey = \"wing.flow.velocity_m_s\"\n"
     "values = [30.0, 200.0]\n", ":5: case 1 (wing.flow.velocity_m_s = 200): "
     "flow.velocity_m_s: Input should be less than or equal to 150"),
    ("[campaign]\nscenario = 3\n\n[[vary]]\nkey = \"wing.flaps.delay_s\"\n"
     "distribution = \"gauss\"\n", ":6: vary wing.flaps.delay_s: distribution = 'gauss': "
     "expected uniform or normal"),
    ("[campaign]\nscenario = 3\n\n[[vary]]\nkey = \"wing.flaps.delay_s\"\n"
     "distribution = \"uniform\"\nbounds = [0.0, 0.01]\n", "campaign.samples: required with "
     "a distribution"),
    ("[campaign]\nscenario = 3\nsamples = 3\n\n[[vary]]\nkey = \"wing.flaps.delay_s\"\n"
     "values = [0.0]\n", ":3: campaign.samples: needs at least one [[vary]] with a "
     "distribution"),
    ("[campaign]\nscenario = 3\n\n[accept]\ngla_rms_reduction = 0.66\n",
     ":5: accept.gla_rms_reduction: expected { min = X }"),
    ("[campaign]\nscenario = 3\n\n[[vary]]\nkey = \"wing.structure.modes.bending9.index\"\n"
     "values = [1]\n", ":5: wing.structure.modes.bending9.index: no element 'bending9'; "
     "allowed: 0..2 or bending1, bending2, torsion1"),
    ("[campaign]\nscenario = 3\n[fixed]\n\"scenario.frequency_hz\" = 5.0\n[[vary]]\n"
     "key = \"scenario.frequency_hz\"\nvalues = [1.0]\n",
     ":6: scenario.frequency_hz: given twice"),
])
def test_bad_spec_is_one_line_with_file_line_key(tmp_path: Path, text: str,
                                                 expected: str) -> None:
    msg = error(tmp_path, text)
    assert msg.startswith(str(tmp_path / "spec.toml")), msg
    assert expected in msg, msg


def test_cli_bad_spec_exits_2_with_one_line(tmp_path: Path) -> None:
    p = write(tmp_path, "[campaign]\nscenario = 3\n\n[[vary]]\nkey = \"wing.nope\"\n"
              "values = [1.0]\n")
    r = subprocess.run([sys.executable, "-m", "sewt.host.cli", "campaign", str(p)],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip().count("\n") == 0
    assert r.stderr.startswith(f"sewt campaign: {p}:5: wing.nope: no key 'nope'"), r.stderr


@pytest.mark.parametrize("name", ["gust_sweep", "airspeed_flap_grid", "wing_monte_carlo"])
def test_examples_load(name: str) -> None:
    s = spec.load(ROOT / "examples" / f"{name}.toml")
    assert len(s.tasks) == {"gust_sweep": 20, "airspeed_flap_grid": 30,
                            "wing_monte_carlo": 500}[name]


def test_case_toml_round_trips(tmp_path: Path) -> None:
    """The per-case wing file the report writes for `sewt sil --wing` loads to the same
    parameters, bit for bit (floats written by repr)."""
    w = load_params().model_dump(mode="json")
    w["flaps"]["cl_delta_per_rad"] = 0.1 + 0.2  # 0.30000000000000004
    p = tmp_path / "wing.toml"
    p.write_text(to_toml(w))
    assert load_params(p).model_dump(mode="json") == w


BANK88 = ("[campaign]\nscenario = 3\n\n[[vary]]\nkey = \"config.pilot.bank_limit_deg\"\n"
          "values = [50.0, 88.0]\n")


def test_a_value_its_block_refuses_fails_the_spec_not_a_case(tmp_path: Path) -> None:
    """pydantic takes bank_limit_deg = 88 (< 90), the pilot_command block's bound is 1.5 rad:
    refused while the spec is read, in the one line of a config file's error (issue 14), not
    as a ParamRangeError from chain.build_definitions in a worker."""
    msg = error(tmp_path, BANK88)
    assert msg == (f"{tmp_path / 'spec.toml'}:5: case 1 (config.pilot.bank_limit_deg = 88): "
                   "pilot.bank_limit_deg = 88.0: outside the allowed range 0 < value <= "
                   "85.943669 (pilot_command block: bank_limit_rad in [0, 1.5] rad)")
    msg = error(tmp_path, BANK88.replace("pilot.bank_limit_deg", "roll_sim.jxx_kgm2")
                .replace("50.0, 88.0", "1e308"))
    assert ":5: case 0 (config.roll_sim.jxx_kgm2 = 1e+308): roll_sim.jxx_kgm2 = 1e+308: " \
           "outside the allowed range " in msg and "(roll_sim block: " in msg


def test_the_campaign_cli_refuses_it_with_one_line(tmp_path: Path) -> None:
    p = write(tmp_path, BANK88)
    r = subprocess.run([sys.executable, "-m", "sewt.host.cli", "campaign", str(p)],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert r.stderr.startswith(f"sewt campaign: {p}:5: case 1 (config.pilot.bank_limit_deg"
                               " = 88): pilot.bank_limit_deg = 88.0: outside"), r.stderr


def test_check_blocks_names_key_value_and_range_without_a_file() -> None:
    from sewt.codegen.config import BlockBoundError, Config, check_blocks

    data = {"pilot": {"bank_limit_deg": 88}}
    with pytest.raises(BlockBoundError) as exc:
        check_blocks(Config.model_validate(data), data)
    assert exc.value.loc == ["pilot", "bank_limit_deg"]
    assert str(exc.value) == ("pilot.bank_limit_deg = 88: outside the allowed range 0 < value "
                              "<= 85.943669 (pilot_command block: bank_limit_rad in [0, 1.5] "
                              "rad)")
    assert isinstance(exc.value, UserError)
    check_blocks(Config())  # the defaults are inside every block's bounds


def test_build_definitions_refuses_it_as_the_user_error_whoever_built_the_config() -> None:
    """Config.model_validate does not check the blocks' bounds; build_definitions does,
    before any block is built (it was a ParamRangeError from the block's constructor)."""
    from sewt.codegen.chain import build_definitions
    from sewt.codegen.config import BlockBoundError, Config

    cfg = Config.model_validate({"pilot": {"bank_limit_deg": 88}})
    with pytest.raises(BlockBoundError) as exc:
        build_definitions(cfg)
    assert str(exc.value).startswith("pilot.bank_limit_deg = 88.0: outside the allowed range")
    with pytest.raises(BlockBoundError) as exc:
        build_definitions(cfg.model_copy(update={"source": "lab.toml"}))
    assert str(exc.value).startswith("lab.toml: pilot.bank_limit_deg = 88.0: outside")
