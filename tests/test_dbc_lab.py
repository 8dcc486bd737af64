"""`sewt dbc import` on lab DBCs with what cantools' own test files have (vehicle.dbc:
extended ids, a signal name in several messages, units 'g' and '', no cycle times;
abs.dbc / multiplex files: multiplexed messages; padding_bit_order.dbc: big-endian
fields): the DBCs are written here, in tmp, from text of our own. And `sewt dbc export`
read back by canmatrix."""

from __future__ import annotations

import json
from pathlib import Path

import cantools
import pytest

from sewt.codegen.interfaces.dbc_units import G0_M_S2
from sewt.host.cli import main

# A tunnel rig's DBC: the balance big-endian in Nm on a multiplexed message (the mux
# selects balance vs. temperature pages), accelerations in g, the same signal name
# (AccX) in two messages, one message with a GenMsgCycleTime and others without.
LAB_DBC = '''VERSION ""
NS_ :
BS_:
BU_: RIG
BO_ 2147484928 BALANCE_RAW: 8 RIG
 SG_ Page M : 0|2@1+ (1,0) [0|3] "" Vector__XXX
 SG_ Mx m0 : 15|16@0- (0.01,-2) [-300|300] "Nm" Vector__XXX
 SG_ Temp m1 : 15|16@0- (0.1,0) [-40|120] "degC" Vector__XXX
BO_ 2147484929 BALANCE: 8 RIG
 SG_ BALANCE_MX_RAW : 7|16@0- (0.01,-2) [-300|300] "Nm" Vector__XXX
BO_ 2147484930 IMU_A: 8 RIG
 SG_ AccX : 0|16@1- (0.0005,0) [-16|16] "g" Vector__XXX
 SG_ AccY : 16|16@1- (0.0005,0) [-16|16] "g" Vector__XXX
BO_ 2147484931 IMU_B: 8 RIG
 SG_ AccX : 0|16@1- (0.0005,0.25) [-16|16] "g" Vector__XXX
 SG_ AccZ : 16|16@1- (0.004,0) [-100|100] "" Vector__XXX
 SG_ Temp : 32|8@1- (1,0) [-40|80] "degC" Vector__XXX
 SG_ Dead : 40|8@1- (0,1) [0|0] "g" Vector__XXX
BA_DEF_ BO_ "GenMsgCycleTime" INT 0 65535;
BA_DEF_DEF_ "GenMsgCycleTime" 0;
BA_ "GenMsgCycleTime" BO_ 2147484930 1;
BA_ "GenMsgCycleTime" BO_ 2147484931 2;
'''

GOOD = ["--map", "acc1=IMU_A.AccX", "--map", "acc2=AccY", "--map", "acc3=IMU_B.AccX",
        "--map", "acc4=AccZ", "--assume-unit", "acc4=m/s^2"]


def _sewt(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def lab(tmp_path: Path) -> Path:
    path = tmp_path / "rig.dbc"
    path.write_text(LAB_DBC)
    db = cantools.database.load_file(str(path), strict=True)  # cantools reads it as we mean
    assert db.get_message_by_name("BALANCE_RAW").is_multiplexed()
    assert db.get_message_by_name("IMU_B").cycle_time == 2
    return path


def _imported(out: Path) -> tuple[dict, str]:
    return json.loads((out / "can_layout.json").read_text()), (out / "daq.toml").read_text()


def test_a_name_in_several_messages_is_chosen_as_message_signal(
        lab: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "imp"
    code, _, err = _sewt(capsys, "dbc", "import", str(lab), "--out", str(out),
                         *GOOD[:4], "--map", "acc3=AccX", *GOOD[6:])
    assert code == 2 and err.count("\n") == 1
    assert "acc3=AccX: AccX is in 2 messages" in err
    assert "--map acc3=IMU_A.AccX or IMU_B.AccX" in err
    assert not out.exists()
    code, _, err = _sewt(capsys, "dbc", "import", str(lab), "--out", str(out), *GOOD)
    assert code == 0, err
    layout, _ = _imported(out)
    where = {s["channel"]: (m["name"], s["dbc_name"]) for m in layout["messages"]
             for s in m["signals"]}
    assert where == {"balance_mx": ("BALANCE", "BALANCE_MX_RAW"), "acc1": ("IMU_A", "AccX"),
                     "acc2": ("IMU_A", "AccY"), "acc3": ("IMU_B", "AccX"),
                     "acc4": ("IMU_B", "AccZ")}
    assert {m["frame_id"] for m in layout["messages"]} == {0x501, 0x502, 0x503}
    assert all(m["extended"] for m in layout["messages"])
    bal = next(m for m in layout["messages"] if m["name"] == "BALANCE")
    assert bal["signals"][0]["byte_order"] == "big_endian"


def test_g_is_converted_with_the_stated_factor(
        lab: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "imp"
    code, stdout, err = _sewt(capsys, "dbc", "import", str(lab), "--out", str(out), *GOOD)
    assert code == 0, err
    assert f"acc1: AccX in g converted to m/s^2: scale and offset x {G0_M_S2!r}" in stdout
    assert "acc4: AccZ taken as m/s^2 (--assume-unit; the DBC says '')" in stdout
    _, toml = _imported(out)
    section = toml.split("[daq.acc3]")[1].split("[daq.")[0]
    assert f"scale = {0.0005 * G0_M_S2!r}" in section
    assert f"offset = {0.25 * G0_M_S2!r}" in section
    assert "scale = 0.01\n" in toml.split("[daq.balance_mx]")[1]  # Nm is N*m: factor 1


def test_units_of_another_quantity_or_unknown_are_refused(
        lab: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "imp"
    code, _, err = _sewt(capsys, "dbc", "import", str(lab), "--out", str(out), *GOOD[:6],
                         "--map", "acc4=IMU_B.Temp")
    assert code == 2 and err.count("\n") == 1
    assert "unknown unit 'degC' (the channel is in 'm/s^2')" in err
    code, _, err = _sewt(capsys, "dbc", "import", str(lab), "--out", str(out), *GOOD[:8])
    assert code == 2 and err.count("\n") == 1
    assert "IMU_B.AccZ (DAQ channel acc4): unknown unit ''" in err and "--assume-unit" in err
    code, _, err = _sewt(capsys, "dbc", "import", str(lab), "--out", str(out), *GOOD[:8],
                         "--assume-unit", "acc4=Nm")
    assert code == 2 and err.count("\n") == 1
    assert "unit 'Nm' is not convertible to the channel's 'm/s^2'" in err
    assert not out.exists()


def test_messages_without_a_cycle_time_get_a_stated_rate_or_rate(
        lab: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "imp"
    code, stdout, err = _sewt(capsys, "dbc", "import", str(lab), "--out", str(out), *GOOD)
    assert code == 0, err
    assert "note: BALANCE: no cycle time in the DBC: 3000 Hz assumed (--rate BALANCE=HZ" in stdout
    assert "IMU_B: no cycle time" not in stdout  # it has GenMsgCycleTime 2 ms
    layout, _ = _imported(out)
    rates = {m["name"]: m["rate_hz"] for m in layout["messages"]}
    assert rates == {"BALANCE": 3000.0, "IMU_A": 1000.0, "IMU_B": 500.0}
    assert "bus load 72 % at 1000000 bit/s" in stdout  # (3000 + 1000 + 500) x 160 bits
    code, stdout, err = _sewt(capsys, "dbc", "import", str(lab), "--out", str(out), *GOOD,
                              "--rate", "IMU_A=1000", "--rate", "BALANCE=2000")
    assert code == 0, err
    assert "no cycle time" not in stdout
    layout, _ = _imported(out)
    assert {m["name"]: m["rate_hz"] for m in layout["messages"]} == {
        "BALANCE": 2000.0, "IMU_A": 1000.0, "IMU_B": 500.0}
    # bus load from those rates: 3 extended 8-byte frames, (2000 + 1000 + 500) x 160 bits
    assert "bus load 56 % at 1000000 bit/s" in stdout


@pytest.mark.parametrize(("args", "says"), [
    (["--rate", "IMU_A=0"], "--rate IMU_A=0: must be a positive number of Hz"),
    (["--rate", "IMU_A=-5"], "--rate IMU_A=-5: must be a positive number of Hz"),
    (["--rate", "IMU_A=fast"], "--rate IMU_A=fast: 'fast' is not a number of Hz"),
    (["--rate", "IMU_A"], "--rate 'IMU_A': expected MESSAGE=HZ"),
    (["--rate", "IMU_A=nan"], "--rate IMU_A=nan: must be a positive number of Hz"),
    (["--rate", "NOPE=10"], "--rate NOPE=10: no message NOPE in"),
    (["--bitrate", "-1"], "--bitrate -1: must be a positive number of bit/s"),
    (["--bitrate", "0"], "--bitrate 0: must be a positive number of bit/s"),
    (["--map", "acc2=IMU_B.Dead"], "IMU_B.Dead (DAQ channel acc2): scale 0: must be finite"),
    (["--map", "balance_mx=Mx"], "BALANCE_RAW.Mx (DAQ channel balance_mx) is multiplexed"),
    (["--bitrate", "100000"], "exceeds 100 %"),
])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(
        lab: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
        args: list[str], says: str) -> None:
    out = tmp_path / "imp"
    code, stdout, err = _sewt(capsys, "dbc", "import", str(lab), "--out", str(out), *GOOD,
                              *args)
    assert code == 2, (stdout, err)
    assert err.count("\n") == 1 and says in err, err
    assert "Traceback" not in err
    assert not out.exists()


def test_export_cycle_time_and_timeout_are_attributes_canmatrix_reads(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import canmatrix.formats

    layout = tmp_path / "layout.json"
    layout.write_text(json.dumps({"format": "sewt-can-layout/1", "bitrate": 1000000,
                                  "messages": [
        {"name": "DAQ_BALANCE", "frame_id": 256, "dlc": 8, "rate_hz": 500.0,
         "timeout_ms": 20.0, "signals": [{"channel": "balance_mx", "start_bit": 0,
                                          "length": 16, "byte_order": "little_endian",
                                          "signed": True}]},
        {"name": "DAQ_ACC", "frame_id": 257, "dlc": 8, "rate_hz": 3000.0, "timeout_ms": 5.0,
         "signals": [{"channel": f"acc{i}", "start_bit": 16 * (i - 1), "length": 16,
                      "byte_order": "little_endian", "signed": True} for i in range(1, 5)]},
    ]}))
    cfg = tmp_path / "cfg.toml"
    cfg.write_text(f'[daq]\ncan_layout = "{layout}"\n')
    dbc = tmp_path / "daq.dbc"
    code, stdout, err = _sewt(capsys, "dbc", "export", "--config", str(cfg), str(dbc))
    assert code == 0, err
    assert "note: DAQ_ACC: GenMsgCycleTime 1 ms stands for 3000 Hz" in stdout
    assert "DAQ_BALANCE: GenMsgCycleTime" not in stdout  # 2 ms is exact
    db = canmatrix.formats.loadp_flat(str(dbc))
    frames = {f.name: f for f in db.frames}
    assert frames["DAQ_BALANCE"].cycle_time == 2 and frames["DAQ_ACC"].cycle_time == 1
    assert float(frames["DAQ_BALANCE"].attributes["SewtTimeoutMs"]) == 20.0
    assert float(frames["DAQ_ACC"].attributes["SewtRateHz"]) == 3000.0
    text = dbc.read_text()
    assert 'BA_DEF_ BO_  "SewtTimeoutMs" FLOAT' in text
    # without the comment, the import takes rate and timeout from the attributes
    dbc.write_text("\n".join(ln for ln in text.splitlines() if not ln.startswith("CM_ BO_")))
    out = tmp_path / "back"
    code, stdout, err = _sewt(capsys, "dbc", "import", str(dbc), "--out", str(out))
    assert code == 0, err
    back, _ = _imported(out)
    assert [(m["rate_hz"], m["timeout_ms"]) for m in back["messages"]] == [(500.0, 20.0),
                                                                           (3000.0, 5.0)]


# ---- real-world DBCs as installed: canmatrix's own files, read where pip put them --------

def _installed(name: str) -> Path:
    import canmatrix

    path = Path(canmatrix.__file__).parent / name
    if not path.is_file():
        pytest.skip(f"{name} is not installed with canmatrix")
    return path


UNITS = ["--assume-unit", "balance_mx=N*m", "--assume-unit", "acc1=m/s^2", "--assume-unit",
         "acc2=g", "--assume-unit", "acc3=m/s^2", "--assume-unit", "acc4=m/s^2"]
J1939 = ["--map", "balance_mx=VDC2.Yaw_Rate", "--map", "acc1=VDC2.Lateral_Acceleration",
         "--map", "acc2=VDC2.Longitudinal_Acceleration", "--map",
         "acc3=EBC5.XBR_Acceleration_Limit", "--map", "acc4=XBR.External_Acceleration_Demand",
         *UNITS, "--rate", "VDC2=100", "--rate", "EBC5=100", "--rate", "XBR=100"]


def _same_fields_as_the_lab_dbc(lab: Path, out: Path, tmp_path: Path) -> None:
    """Every imported message decodes raw counts as the lab's DBC does, over random frames
    (our export of the imported layout against the lab's own message, both by cantools)."""
    import numpy as np

    from sewt.codegen.config import load_config
    from sewt.codegen.interfaces import build_interfaces
    from sewt.codegen.interfaces.dbc import export_dbc

    theirs = cantools.database.load_file(str(lab), strict=False)
    ours_path = tmp_path / "ours.dbc"
    export_dbc(build_interfaces(load_config(out / "daq.toml")).can, ours_path)
    ours = cantools.database.load_file(str(ours_path))
    layout, _ = _imported(out)
    rng = np.random.default_rng(7)
    for m in layout["messages"]:
        lab_msg = theirs.get_message_by_name(m["name"])
        our_msg = ours.get_message_by_frame_id(lab_msg.frame_id)
        assert our_msg.is_extended_frame == lab_msg.is_extended_frame
        for _ in range(200):
            frame = rng.integers(0, 256, lab_msg.length, dtype=np.uint8).tobytes()
            got = our_msg.decode(frame, decode_choices=False, scaling=False)
            want = lab_msg.decode(frame, decode_choices=False, scaling=False)
            for s in m["signals"]:  # the export names each signal as the lab's DBC did
                assert got[s["dbc_name"]] == want[s["dbc_name"]], (m["name"], s, frame.hex())


def test_j1939_database_imports_the_valid_messages_it_is_asked_for(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """canmatrix's j1939.dbc (357 messages, no units, no cycle times, 18 messages that fail
    cantools' strict checks: multi-packet ones longer than 8 bytes, overlapping signals):
    the messages the channels are mapped onto are checked and used, the rest is not
    refused with them (issue 13 §4)."""
    lab = _installed("j1939.dbc")
    out = tmp_path / "imp"
    code, stdout, err = _sewt(capsys, "dbc", "import", str(lab), "--out", str(out), *J1939)
    assert code == 0, err
    assert f"note: {lab.name}: " in stdout  # what cantools' strict reading refuses, stated
    assert "not in a message that carries a DAQ channel, so not in the way" in stdout
    assert "acc2: Longitudinal_Acceleration in g (--assume-unit; the DBC says '') converted " \
           "to m/s^2: scale and offset x 9.80665" in stdout
    assert stdout.rstrip().endswith("3 messages, bus load 5 % at 1000000 bit/s")
    layout, toml = _imported(out)
    assert [(m["name"], m["frame_id"]) for m in layout["messages"]] == [
        ("VDC2", 0xF00900), ("EBC5", 0xFDC400), ("XBR", 0x40000)]
    assert f"[daq.acc2]\nscale = {G0_M_S2!r}" in toml
    _same_fields_as_the_lab_dbc(lab, out, tmp_path)


@pytest.mark.parametrize(("args", "says"), [
    ([], "no signal for DAQ channel(s) balance_mx, acc1, acc2, acc3, acc4"),
    ([*J1939, "--map", "acc1=DISP1.Text_Display_Character"],
     "DISP1.Text_Display_Character (DAQ channel acc1) is a 1600-bit signal"),
    ([*J1939, "--map", "acc1=Message_Counter"], "--map acc1=Message_Counter:"),
    ([*J1939[:-6]], "bus load"),  # three messages without a cycle time: 3000 Hz each
])
def test_j1939_refusals_are_one_line_and_write_nothing(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], says: str) -> None:
    lab = _installed("j1939.dbc")
    out = tmp_path / "imp"
    code, stdout, err = _sewt(capsys, "dbc", "import", str(lab), "--out", str(out), *args)
    assert code == 2, (stdout, err)
    assert err.count("\n") == 1 and says in err and "Traceback" not in err, err
    assert not out.exists()


def test_canmatrix_frame_decoding_dbc_big_endian_fields_and_its_refusals(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """canmatrix's tests/test_frame_decoding.dbc: big-endian odd fields (testFrame1), a
    float signal and a multiplexed message whose signals overlap (muxTestFrame)."""
    lab = _installed("tests/test_frame_decoding.dbc")
    good = ["--map", "balance_mx=sig4", "--map", "acc1=sig2", "--map", "acc2=sig3", "--map",
            "acc3=sig7", "--map", "acc4=secSig10", *UNITS, "--rate", "testFrame1=100",
            "--rate", "testFrame2=100"]
    out = tmp_path / "imp"
    code, stdout, err = _sewt(capsys, "dbc", "import", str(lab), "--out", str(out), *good)
    assert code == 0, err
    assert "not in a message that carries a DAQ channel, so not in the way" in stdout
    _same_fields_as_the_lab_dbc(lab, out, tmp_path)
    for args, says in (
            (["--map", "balance_mx=floatSignal1"], "testFrameFloat.floatSignal1 (DAQ channel "
             "balance_mx) is a float signal; DAQ channels are integer counts"),
            (["--map", "acc4=muxSig9"], "message muxTestFrame (DAQ channel acc4): The signals "
             "muxSig7 and muxSig8 are overlapping in message muxTestFrame.")):
        bad = tmp_path / "bad"
        code, stdout, err = _sewt(capsys, "dbc", "import", str(lab), "--out", str(bad), *good,
                                  *args, "--rate", "muxTestFrame=100")
        assert code == 2 and err.count("\n") == 1 and says in err, err
        assert not bad.exists()


def test_a_utf8_dbc_is_read_as_utf8_and_a_cp1252_one_as_cp1252(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Current tools write UTF-8 (`m/s²`), older ones cp1252 (`°`, one byte): both units
    are read as written, so that m/s² is m/s^2 (factor 1) and not the unknown 'm/sÂ²'."""
    text = LAB_DBC.replace('"" Vector__XXX\n SG_ Temp : 32', '"m/s²" Vector__XXX\n SG_ Temp : 32')
    assert text != LAB_DBC
    (tmp_path / "utf8.dbc").write_bytes(text.replace("\n", "\r\n").encode("utf-8"))
    out = tmp_path / "imp"
    code, stdout, err = _sewt(capsys, "dbc", "import", str(tmp_path / "utf8.dbc"),
                              "--out", str(out), *GOOD[:8])
    assert code == 0, err
    assert "acc4: AccZ" not in stdout  # m/s² is the channel's unit: nothing to state
    assert "scale = 0.004\n" in (out / "daq.toml").read_text().split("[daq.acc4]")[1]
    latin = text.replace("m/s²", "°C")
    (tmp_path / "cp1252.dbc").write_bytes(latin.encode("cp1252"))
    code, _, err = _sewt(capsys, "dbc", "import", str(tmp_path / "cp1252.dbc"),
                         "--out", str(tmp_path / "imp2"), *GOOD[:8])
    assert code == 2 and "IMU_B.AccZ (DAQ channel acc4): unknown unit '°C'" in err


def test_a_flaw_outside_the_daq_messages_is_stated_and_one_inside_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """cantools' strict reading refuses overlapping signals anywhere in the file; the import
    takes a DBC whose only flaw is in a message the DAQ does not use, and says so."""
    flawed = LAB_DBC.replace("BA_DEF_ BO_", '''BO_ 1536 HEATER: 8 RIG
 SG_ HtrRes : 40|16@1+ (0.1,0) [0|6425.5] "ohm" Vector__XXX
 SG_ MaxRes : 32|16@1+ (250,0) [0|62500] "kohm" Vector__XXX
BA_DEF_ BO_''', 1)
    path = tmp_path / "flawed.dbc"
    path.write_text(flawed)
    with pytest.raises(Exception, match="overlapping"):
        cantools.database.load_file(str(path), strict=True)
    out = tmp_path / "imp"
    code, stdout, err = _sewt(capsys, "dbc", "import", str(path), "--out", str(out), *GOOD)
    assert code == 0, err
    assert ('note: flawed.dbc: DBC: "The signals HtrRes and MaxRes are overlapping in message '
            'HEATER." (cantools\' strict reading): not in a message that carries a DAQ '
            "channel") in stdout
    code, _, err = _sewt(capsys, "dbc", "import", str(path), "--out", str(tmp_path / "imp2"),
                         *GOOD, "--map", "acc4=HtrRes")
    assert code == 2 and err.count("\n") == 1 and not (tmp_path / "imp2").exists()
    assert ("message HEATER (DAQ channel acc4): The signals HtrRes and MaxRes are overlapping"
            in err)
