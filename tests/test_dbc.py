"""DAQ CAN definitions: one source of truth with [daq], DBC export/import, validation errors."""

from __future__ import annotations

import json
from pathlib import Path

import cantools
import pytest

from sewt.codegen.blocks import daq_map, pwm_map
from sewt.codegen.config import Config, load_config
from sewt.codegen.interfaces import build_interfaces, bus_load
from sewt.codegen.interfaces.can_daq import LAYOUT_FORMAT, default_layout, layout_to_dict
from sewt.codegen.interfaces.dbc import export_dbc, import_dbc
from sewt.codegen.interfaces.pwm import PwmChannel, validate_pwm
from sewt.errors import UserError
from sewt.host.cli import main


def _sewt(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    """The CLI in-process (same code path as the console script, without the start-up)."""
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def _layout_file(tmp: Path, messages: list[dict[str, object]], bitrate: int = 1_000_000) -> Path:
    path = tmp / "layout.json"
    path.write_text(json.dumps({"format": LAYOUT_FORMAT, "bitrate": bitrate,
                                "messages": messages}))
    return path


def _default_messages() -> list[dict[str, object]]:
    return list(layout_to_dict(default_layout())["messages"])


def test_can_numbers_are_the_daq_map_numbers() -> None:
    cfg = Config.model_validate({"daq": {"acc2": {"scale": 0.0125, "offset": -3.0,
                                                  "raw_min": -1000, "raw_max": 2000}}})
    daq = build_interfaces(cfg).can
    block = daq_map.build(cfg)
    params = {p.name: p.value for p in block.params}
    for s in daq.signals():
        assert s.scale == params[f"{s.channel}_scale"]
        assert s.offset == params[f"{s.channel}_offset"]
        c = getattr(cfg.daq, s.channel)
        assert (s.raw_min, s.raw_max) == (c.raw_min, c.raw_max)
    assert {s.model_input for s in daq.signals()} == {s.name for s in daq_map.INPUTS}


def test_pwm_channels_are_the_pwm_map_numbers() -> None:
    cfg = Config()
    pwm = build_interfaces(cfg).pwm
    params = {p.name: p.value for p in pwm_map.build(cfg).params}
    for c in pwm:
        assert c.neutral_ns == params[f"{c.name}_neutral_ns"]
        assert c.direction * c.gain_ns_per_rad == params[f"{c.name}_gain_ns_per_rad"]
        assert (c.min_ns, c.max_ns) == (params[f"{c.name}_min_ns"], params[f"{c.name}_max_ns"])
        assert c.period_ns == 1_785_714


def test_export_is_read_back_by_cantools(tmp_path: Path) -> None:
    cfg = Config()
    daq = build_interfaces(cfg).can
    path = tmp_path / "daq.dbc"
    export_dbc(daq, path)
    db = cantools.database.load_file(str(path))
    assert [m.frame_id for m in db.messages] == [m.frame_id for m in daq.messages]
    for m in daq.messages:
        dm = db.get_message_by_frame_id(m.frame_id)
        assert dm.length == m.dlc and dm.name == m.name
        for s in m.signals:
            ds = dm.get_signal_by_name(s.name)
            assert (ds.start, ds.length, ds.byte_order, ds.is_signed) == (
                s.start_bit, s.length, s.byte_order, s.signed)
            assert (ds.scale, ds.offset) == (s.scale, s.offset)
            assert ds.minimum == s.raw_min * s.scale + s.offset
            assert ds.maximum == s.raw_max * s.scale + s.offset


def test_import_of_the_export_gives_back_the_same_layout_and_numbers(tmp_path: Path) -> None:
    cfg = Config.model_validate({"daq": {"acc4": {"scale": 0.02, "offset": 1.5,
                                                  "raw_min": -20000, "raw_max": 20000}}})
    path = tmp_path / "daq.dbc"
    export_dbc(build_interfaces(cfg).can, path)
    layout, toml = import_dbc(path)
    assert layout["messages"] == [
        {**m, "signals": [{**s, "dbc_name": s["channel"]} for s in m["signals"]]}
        for m in _default_messages()
    ]
    (tmp_path / "layout.json").write_text(json.dumps(layout))
    cfg_file = tmp_path / "daq.toml"
    cfg_file.write_text(toml.replace("LAYOUT_PATH", str(tmp_path / "layout.json")))
    back = load_config(cfg_file)
    assert back.daq.model_dump(exclude={"can_layout"}) == cfg.daq.model_dump(
        exclude={"can_layout"})


def test_import_maps_a_lab_dbc_by_name_and_explicit_map(tmp_path: Path) -> None:
    lab = tmp_path / "lab.dbc"
    lab.write_text('''VERSION ""
NS_ :
BS_:
BU_: DAQ
BO_ 1280 BALANCE: 8 DAQ
 SG_ BALANCE_MX_RAW : 7|16@0- (0.01,-2) [-300|300] "Nm" Vector__XXX
 SG_ Temperature : 23|8@0+ (1,0) [0|255] "C" Vector__XXX
BO_ 1281 ACCEL: 8 DAQ
 SG_ Acc1 : 0|16@1- (0.004,0) [0|0] "m/s2" Vector__XXX
 SG_ Acc2 : 16|16@1- (0.004,0) [0|0] "m/s2" Vector__XXX
 SG_ ACC3 : 32|16@1- (0.004,0) [0|0] "m/s2" Vector__XXX
 SG_ TipTE : 48|16@1- (0.004,0) [0|0] "m/s2" Vector__XXX
''')
    with pytest.raises(UserError, match=r"no signal for DAQ channel.*acc4"):
        import_dbc(lab)
    layout, toml = import_dbc(lab, {"acc4": "TipTE"})
    bal = layout["messages"][0]
    assert bal["frame_id"] == 1280 and bal["signals"][0]["byte_order"] == "big_endian"
    assert bal["signals"][0]["dbc_name"] == "BALANCE_MX_RAW"
    assert "raw_min = -29800" in toml and "raw_max = 30200" in toml
    (tmp_path / "layout.json").write_text(json.dumps(layout))
    cfg_file = tmp_path / "daq.toml"
    cfg_file.write_text(toml.replace("LAYOUT_PATH", str(tmp_path / "layout.json")))
    daq = build_interfaces(load_config(cfg_file)).can
    assert [s.name for s in daq.signals()] == ["BALANCE_MX_RAW", "Acc1", "Acc2", "ACC3", "TipTE"]


def _cfg_with_layout(path: Path) -> Config:
    return Config.model_validate({"daq": {"can_layout": str(path)}})


def test_overlapping_signals_are_refused(tmp_path: Path) -> None:
    msgs = _default_messages()
    msgs[1]["signals"][1]["start_bit"] = 8  # type: ignore[index]
    with pytest.raises(UserError, match=r"acc2: overlaps signal acc1 at bit 8"):
        build_interfaces(_cfg_with_layout(_layout_file(tmp_path, msgs)))


def test_dlc_overflow_is_refused(tmp_path: Path) -> None:
    msgs = _default_messages()
    msgs[0]["dlc"] = 1
    with pytest.raises(UserError, match=r"DAQ_BALANCE.*balance_mx.*overflow the DLC of 1 bytes"):
        build_interfaces(_cfg_with_layout(_layout_file(tmp_path, msgs)))


def test_raw_range_must_fit_the_field(tmp_path: Path) -> None:
    cfg = Config.model_validate({"daq": {"acc1": {"scale": 0.005, "raw_max": 40000}}})
    with pytest.raises(UserError, match=r"acc1.*-32768..40000.*signed 16-bit"):
        build_interfaces(cfg)


def test_bus_load_warns_over_70_and_fails_over_100(tmp_path: Path) -> None:
    assert bus_load(build_interfaces(Config()).can) == pytest.approx(0.63)
    warn = build_interfaces(_cfg_with_layout(_layout_file(tmp_path, _default_messages(), 800_000)))
    assert warn.warnings and "79 %" in warn.warnings[0] and "over 70 %" in warn.warnings[0]
    with pytest.raises(UserError, match=r"bus load 126 % at 500000 bit/s exceeds 100 %"):
        build_interfaces(_cfg_with_layout(_layout_file(tmp_path, _default_messages(), 500_000)))


def test_standard_servo_pulses_do_not_fit_560_hz() -> None:
    bad = PwmChannel("flap3", 0, 2, 560.0, 1.5e6, 1.0e6, 2.0e6, 1, 5e5, 0.26, 8.7)
    ok = PwmChannel("flap1", 0, 0, 560.0, 7.6e5, 4e5, 1.12e6, 1, 5e5, 0.26, 8.7)
    validate_pwm([ok])
    with pytest.raises(UserError) as exc:
        validate_pwm([ok, bad])
    msg = str(exc.value)
    assert msg.startswith("PWM flap3: pulse range 1000–2000 µs does not fit the 1786 µs period")
    assert "standard 1000–2000 µs servo pulses do not fit at 560 Hz" in msg
    assert "\n" not in msg


def test_cli_export_prints_bus_load_and_import_errors_are_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, err = _sewt(capsys, "dbc", "export", str(tmp_path / "out.dbc"))
    assert code == 0, err
    assert "bus load 63 % at 1000000 bit/s" in out
    code, out, err = _sewt(capsys, "dbc", "import", str(tmp_path / "out.dbc"),
                           "--out", str(tmp_path / "imp"))
    assert code == 0, err
    assert (tmp_path / "imp" / "can_layout.json").is_file()
    code, out, err = _sewt(capsys, "dbc", "export", str(tmp_path / "no" / "such" / "dir.dbc"))
    assert code == 2 and "cannot write DBC" in err and err.count("\n") == 1
    code, out, err = _sewt(capsys, "dbc", "import", str(tmp_path / "missing.dbc"))
    assert code == 2 and err.count("\n") == 1
    assert "missing.dbc: DBC file not found" in err
    cfg = tmp_path / "servo.toml"
    cfg.write_text("[pwm]\nneutral_ns = [1500000.0, 1500000.0, 1500000.0, 1500000.0]\n"
                   "min_ns = [1000000.0, 1000000.0, 1000000.0, 1000000.0]\n"
                   "max_ns = [2000000.0, 2000000.0, 2000000.0, 2000000.0]\n")
    code, out, err = _sewt(capsys, "dbc", "export", "--config", str(cfg), str(tmp_path / "x.dbc"))
    assert code == 2 and err.count("\n") == 1
    assert "flap1" in err and "standard 1000–2000 µs servo pulses do not fit" in err
