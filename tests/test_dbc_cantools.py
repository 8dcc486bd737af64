"""`sewt dbc import` on cantools' own test DBCs — vehicle.dbc (extended ids, a signal name in
three messages, g and no units, no cycle times, big-endian fields), abs.dbc (ISO-8859-1,
GenMsgCycleTime only as the DBC's default, g with offsets, a multiplexed message, named
values), padding_bit_order.dbc (big-endian 15-bit fields beside 1-bit ones, 64-bit fields,
no units) — and a target generated from each import decoding cantools' frames of the
original DBC bit for bit. The files are not in the repository: `python3 tests/third_party.py`
fetches them from the cantools sdist into build/third_party/ (.ci/run does); without them
these tests skip, or fail under CI.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
from pathlib import Path

import cantools
import numpy as np
import pytest
from test_can_decode import _bits, _build_harness, _payloads
from third_party import cantools_dbc_dir

from sewt.codegen.config import load_config
from sewt.codegen.interfaces import build_interfaces
from sewt.codegen.interfaces.can_daq import frame_bits
from sewt.codegen.interfaces.dbc_units import G0_M_S2
from sewt.host.cli import main


def _real(name: str) -> Path:
    path = cantools_dbc_dir() / name
    if not path.is_file():
        why = (f"{path} is absent: `python3 tests/third_party.py` fetches cantools' test DBCs "
               "from its sdist")
        if os.environ.get("CI"):
            pytest.fail(f"CI: {why}")
        pytest.skip(why)
    return path


def _sewt(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def _refused(capsys: pytest.CaptureFixture[str], out: Path, *args: str) -> str:
    """Exit 2, one line on stderr, nothing written; returns that line."""
    code, stdout, err = _sewt(capsys, "dbc", "import", *args, "--out", str(out))
    assert code == 2, (stdout, err)
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert not out.exists()
    return err


def _imported(capsys: pytest.CaptureFixture[str], out: Path, *args: str) -> str:
    code, stdout, err = _sewt(capsys, "dbc", "import", *args, "--out", str(out))
    assert code == 0, err
    return stdout


def _where(out: Path) -> dict[str, tuple[str, str]]:
    layout = json.loads((out / "can_layout.json").read_text())
    return {s["channel"]: (m["name"], s["dbc_name"]) for m in layout["messages"]
            for s in m["signals"]}


def _decodes_like_cantools(dbc: Path, out: Path, work: Path, n_random: int = 400) -> int:
    """The target generated from the import decodes frames that cantools encodes from the
    original DBC (random payloads, each field at its extremes with the rest of the frame
    random) to cantools' raw counts; the physical values are cantools' by bit pattern where
    the import kept the DBC's scale and offset, else raw·scale + offset of the [daq] numbers
    (what daq_map computes) and the stated unit factor times cantools' value."""
    cfg = load_config(out / "daq.toml")
    daq = build_interfaces(cfg).can
    exe = _build_harness(daq, cfg, work)
    db = cantools.database.load_file(str(dbc))
    rng = np.random.default_rng(20261224)
    lines, expected = [], []
    for i, m in enumerate(daq.messages):
        db_msg = db.get_message_by_name(m.name)
        assert (db_msg.frame_id, db_msg.is_extended_frame, db_msg.length) == (
            m.frame_id, m.extended, m.dlc)
        payloads = (_mux_payloads(db_msg, n_random, rng) if db_msg.is_multiplexed()
                    else _payloads(db_msg, n_random, rng))
        for payload in payloads:
            lines.append(f"D {i} {len(payload)} {payload.hex()}")
            raw = db_msg.decode(payload, decode_choices=False, scaling=False)
            phys = db_msg.decode(payload, decode_choices=False, scaling=True)
            expected.append([(s, db_msg.get_signal_by_name(s.name), int(raw[s.name]),
                              float(phys[s.name])) for s in m.signals])
    res = subprocess.run([str(exe)], input="\n".join(lines) + "\n", capture_output=True,
                         text=True, check=True)
    got = res.stdout.splitlines()
    assert len(got) == len(expected)
    for line, exp, cmd in zip(got, expected, lines, strict=True):
        parts = line.split()
        assert parts[0] == "0", cmd
        for k, (s, dbc_sig, raw, phys) in enumerate(exp):
            c_raw, c_phys = int(parts[1 + 2 * k]), float.fromhex(parts[2 + 2 * k])
            assert c_raw == raw, f"{cmd}: {s.name} raw {c_raw} != cantools {raw}"
            if (s.scale, s.offset) == (dbc_sig.scale, dbc_sig.offset):
                assert _bits(c_phys) == _bits(phys), f"{cmd}: {s.name} {c_phys!r} != {phys!r}"
            else:
                factor = s.scale / dbc_sig.scale
                assert _bits(c_phys) == _bits(raw * s.scale + s.offset), cmd
                assert math.isclose(c_phys, factor * phys, rel_tol=1e-12, abs_tol=1e-12), cmd
    return len(got)


def _mux_payloads(db_msg: cantools.database.Message, n: int,
                  rng: np.random.Generator) -> list[bytes]:
    """Random payloads of a multiplexed message, the multiplexor set to each of its ids in
    turn (cantools decodes no other): the multiplexor's bits from cantools' encode of a
    message holding the multiplexor alone, at its place."""
    mux = next(s for s in db_msg.signals if s.is_multiplexer)
    ids = sorted({i for s in db_msg.signals if s.multiplexer_signal == mux.name
                  for i in s.multiplexer_ids or []})
    alone = cantools.database.Message(
        frame_id=db_msg.frame_id, name="MUX", length=db_msg.length,
        signals=[cantools.database.Signal(mux.name, mux.start, mux.length, mux.byte_order)])
    mask = _signal_bits(alone, alone.signals[0])
    out = []
    for k in range(n):
        select = alone.encode({mux.name: ids[k % len(ids)]}, scaling=False, strict=False)
        noise = bytes(rng.integers(0, 256, db_msg.length, dtype=np.uint8))
        out.append(bytes((a & m) | (b & ~m & 0xFF) for a, b, m in zip(select, noise, mask,
                                                                        strict=True)))
    return out


def _signal_bits(db_msg: cantools.database.Message, sig: cantools.database.Signal) -> bytes:
    """The bytes mask of `sig`'s bits (one encode per bit of the field)."""
    mask = bytearray(db_msg.length)
    for bit in range(sig.length):
        frame = db_msg.encode({sig.name: 1 << bit}, scaling=False, strict=False)
        mask = bytearray(x | y for x, y in zip(mask, frame, strict=True))
    return bytes(mask)


# ---------------------------------------------------------------------------------------
# vehicle.dbc


VEHICLE_MAP = ["--map", "balance_mx=Analog_1",
               "--map", "acc1=RT_IMU06_Accel.Accel_Longitudinal",
               "--map", "acc2=RT_IMU06_Accel.Accel_Lateral",
               "--map", "acc3=RT_IMU06_Accel.Accel_Vertical",
               "--map", "acc4=RT_DL1MK3_Accel.Accel_Vertical",
               "--assume-unit", "balance_mx=Nm"]
VEHICLE_RATES = ["--rate", "RT_DL1MK3_Analog_1=1000", "--rate", "RT_IMU06_Accel=1000",
                 "--rate", "RT_DL1MK3_Accel=1000"]


def test_vehicle_dbc_name_in_three_messages_units_and_missing_cycle_times(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    dbc = _real("vehicle.dbc")
    out = tmp_path / "imp"
    # no signal is named after a DAQ channel: all five asked for
    err = _refused(capsys, out, str(dbc))
    assert ("no signal for DAQ channel(s) balance_mx, acc1, acc2, acc3, acc4 (match by name, "
            "or pass --map CHANNEL=SIGNAL)") in err
    # Accel_Vertical is in three messages: chosen as MESSAGE.SIGNAL, all three named
    err = _refused(capsys, out, str(dbc), *VEHICLE_MAP[:8], "--map", "acc4=Accel_Vertical")
    assert "--map acc4=Accel_Vertical: Accel_Vertical is in 3 messages" in err
    assert ("choose one: --map acc4=RT_DL1MK3_Accel.Accel_Vertical or "
            "RT_IMU06_Accel.Accel_Vertical or RT_SB_Accel.Accel_Vertical") in err
    # Analog_1 has no unit: refused unless stated
    err = _refused(capsys, out, str(dbc), *VEHICLE_MAP[:10])
    assert ("RT_DL1MK3_Analog_1.Analog_1 (DAQ channel balance_mx): unknown unit '' "
            "(the channel is in 'N*m')") in err and "--assume-unit" in err
    # no cycle times: 3000 Hz assumed, stated, and the bus load it makes refused by name
    code, stdout, err = _sewt(capsys, "dbc", "import", str(dbc), *VEHICLE_MAP,
                              "--out", str(out))
    assert code == 2 and err.count("\n") == 1 and not out.exists()
    for name in ("RT_DL1MK3_Analog_1", "RT_IMU06_Accel", "RT_DL1MK3_Accel"):
        assert (f"note: {name}: no cycle time in the DBC: 3000 Hz assumed "
                f"(--rate {name}=HZ sets it)") in stdout
    # 2 extended 8-byte frames (160 bits) and one 2-byte frame (100 bits) at 3 kHz
    assert "bus load 126 % at 1000000 bit/s exceeds 100 %" in err
    assert ("3000 Hz assumed for RT_DL1MK3_Analog_1, RT_IMU06_Accel, RT_DL1MK3_Accel: no "
            "cycle time in the DBC; --rate MESSAGE=HZ sets it") in err
    assert (frame_bits(8, True), frame_bits(2, True)) == (160, 100)
    # with the rates: written, g converted with the stated factor, the bus load from them
    stdout = _imported(capsys, out, str(dbc), *VEHICLE_MAP, *VEHICLE_RATES)
    assert "no cycle time" not in stdout
    for ch, sig in (("acc1", "Accel_Longitudinal"), ("acc4", "Accel_Vertical")):
        assert (f"note: {ch}: {sig} in g converted to m/s^2: scale and offset x "
                f"{G0_M_S2!r}") in stdout
    assert "note: balance_mx: Analog_1 taken as Nm (--assume-unit; the DBC says '')" in stdout
    assert "3 messages, bus load 42 % at 1000000 bit/s" in stdout  # (160+160+100) x 1 kHz
    assert _where(out) == {
        "balance_mx": ("RT_DL1MK3_Analog_1", "Analog_1"),
        "acc1": ("RT_IMU06_Accel", "Accel_Longitudinal"),
        "acc2": ("RT_IMU06_Accel", "Accel_Lateral"),
        "acc3": ("RT_IMU06_Accel", "Accel_Vertical"),
        "acc4": ("RT_DL1MK3_Accel", "Accel_Vertical")}
    layout = json.loads((out / "can_layout.json").read_text())
    assert all(m["extended"] and m["rate_hz"] == 1000.0 for m in layout["messages"])
    assert layout["messages"][0]["signals"][0]["byte_order"] == "big_endian"
    toml = (out / "daq.toml").read_text()
    assert f"scale = {0.001 * G0_M_S2!r}" in toml.split("[daq.acc1]")[1].split("[daq.")[0]
    # -65..65 g at 0.001 g/count is wider than int16: the field's own range
    assert "raw_min = -32768\nraw_max = 32767" in toml.split("[daq.acc4]")[1]


def test_vehicle_dbc_import_decodes_bit_exact_with_cantools(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    dbc = _real("vehicle.dbc")
    out = tmp_path / "imp"
    _imported(capsys, out, str(dbc), *VEHICLE_MAP, *VEHICLE_RATES)
    assert _decodes_like_cantools(dbc, out, tmp_path) > 1000


def test_vehicle_dbc_extended_frames_are_received_by_id_and_averaged(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Frames cantools encodes from vehicle.dbc, given to the generated receiver by id: the
    extended ids are heard (the same id as a standard frame is not), and the step's model
    inputs are the raw counts."""
    dbc = _real("vehicle.dbc")
    out = tmp_path / "imp"
    _imported(capsys, out, str(dbc), *VEHICLE_MAP, *VEHICLE_RATES)
    cfg = load_config(out / "daq.toml")
    daq = build_interfaces(cfg).can
    exe = _build_harness(daq, cfg, tmp_path)
    db = cantools.database.load_file(str(dbc))
    raw = {"balance_mx": 54321, "acc1": -1234, "acc2": 32767, "acc3": -32768, "acc4": 5}
    script = []
    for m in daq.messages:
        lab = db.get_message_by_name(m.name)
        values = {s.name: 0 for s in lab.signals}
        values.update({s.name: raw[s.channel] for s in m.signals})
        script.append(f"R {m.frame_id:x} 1 {lab.encode(values, scaling=False).hex()}")
    first = daq.messages[0]
    script += [f"R {first.frame_id:x} 0 {'00' * first.dlc}", "S"]
    res = subprocess.run([str(exe)], input="\n".join(script) + "\n", capture_output=True,
                         text=True, check=True)
    *rcs, step = res.stdout.splitlines()
    assert [int(rc) for rc in rcs] == [0, 0, 0, -2]
    fields = step.split()
    assert [float.fromhex(v) for v in fields[:5]] == [
        raw[ch] for ch in ("balance_mx", "acc1", "acc2", "acc3", "acc4")]
    assert fields[5:] == ["1", "0", "1", "0"]  # all fresh, in range, 1 unknown id, 0 bad DLC


# ---------------------------------------------------------------------------------------
# abs.dbc

ABS_MAP = ["--map", "acc1=AX1", "--map", "acc2=AY1", "--map", "acc3=AZ",
           "--map", "acc4=AX1_ABS_int"]


def test_abs_dbc_units_multiplexed_and_default_cycle_time(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    dbc = _real("abs.dbc")
    out = tmp_path / "imp"
    err = _refused(capsys, out, str(dbc), *ABS_MAP, "--map", "balance_mx=P_FA")
    assert "BREMSE_53.P_FA (DAQ channel balance_mx): unknown unit 'bar'" in err
    err = _refused(capsys, out, str(dbc), *ABS_MAP, "--map", "balance_mx=Yaw_Rate")
    assert "MM5_10_TX1.Yaw_Rate (DAQ channel balance_mx): unknown unit '°/s'" in err  # cp1252
    err = _refused(capsys, out, str(dbc), *ABS_MAP, "--map", "balance_mx=AY1_ABS_int",
                   "--assume-unit", "balance_mx=g")
    assert "unit 'g' is not convertible to the channel's 'N*m'" in err
    for sig in ("Mplx_SW_Info", "Ecu_serial"):  # the multiplexor, a multiplexed signal
        err = _refused(capsys, out, str(dbc), *ABS_MAP, "--map", f"balance_mx={sig}",
                       "--assume-unit", "balance_mx=Nm")
        assert f"BREMSE_52.{sig} (DAQ channel balance_mx) is multiplexed; not supported" in err
    # bar taken as N*m by the operator's word; the rates are the DBC's default cycle time
    stdout = _imported(capsys, out, str(dbc), *ABS_MAP, "--map", "balance_mx=P_FA",
                       "--assume-unit", "balance_mx=Nm")
    assert "note: balance_mx: P_FA taken as Nm (--assume-unit; the DBC says 'bar')" in stdout
    assert ("note: MM5_10_TX2: 100 Hz from the DBC's default GenMsgCycleTime 10 ms "
            "(--rate MM5_10_TX2=HZ sets it)") in stdout
    assert "no cycle time" not in stdout
    assert f"note: acc4: AX1_ABS_int in g converted to m/s^2: scale and offset x {G0_M_S2!r}" \
        in stdout
    # 5 standard 8-byte frames (135 bits) at 100 Hz: 67,500 bit/s
    assert frame_bits(8) == 135 and "5 messages, bus load 7 % at 1000000 bit/s" in stdout
    toml = (out / "daq.toml").read_text()
    acc1 = toml.split("[daq.acc1]")[1].split("[daq.")[0]
    assert f"scale = {0.000127465 * G0_M_S2!r}" in acc1
    assert f"offset = {-4.1768 * G0_M_S2!r}" in acc1
    assert "raw_min = 0\nraw_max = 65534" in acc1  # [-4.1768|4.1765] g: not the top count
    layout = json.loads((out / "can_layout.json").read_text())
    assert {m["name"]: (m["rate_hz"], m["timeout_ms"]) for m in layout["messages"]} == {
        n: (100.0, 50.0) for n in ("BREMSE_53", "MM5_10_TX2", "MM5_10_TX1", "MM5_10_TX3",
                                   "BREMSE_51")}
    # a signal with named values is taken as a number, and that is said
    stdout = _imported(capsys, out, str(dbc), *ABS_MAP, "--map", "balance_mx=Diag_FL",
                       "--assume-unit", "balance_mx=Nm")
    assert ('note: balance_mx: Diag_FL has named values (VAL_ 2 "Signal error", '
            '1 "Line error", 0 "Signal ok"): decoded as numbers') in stdout
    # a refusal leaves an earlier import in DIR as it was (the bus load, here)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    code, _, err = _sewt(capsys, "dbc", "import", str(dbc), *ABS_MAP, "--map",
                         "balance_mx=P_FA", "--assume-unit", "balance_mx=Nm",
                         "--rate", "BREMSE_53=8000", "--out", str(out))
    assert code == 2 and "bus load 113 % at 1000000 bit/s exceeds 100 %" in err  # 8400 x 135
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    # --rate overrides the default cycle time; the bus load follows
    stdout = _imported(capsys, out, str(dbc), *ABS_MAP, "--map", "balance_mx=P_FA",
                       "--assume-unit", "balance_mx=Nm", "--rate", "BREMSE_53=2000",
                       "--rate", "BREMSE_2=50")
    assert "BREMSE_53: 100 Hz" not in stdout
    assert "note: --rate BREMSE_2=50: BREMSE_2 carries no DAQ channel; not used" in stdout
    assert "bus load 32 % at 1000000 bit/s" in stdout  # (2000 + 4 x 100) x 135 bits


def test_abs_dbc_import_decodes_bit_exact_with_cantools(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    dbc = _real("abs.dbc")
    out = tmp_path / "imp"
    _imported(capsys, out, str(dbc), *ABS_MAP, "--map", "balance_mx=P_FA",
              "--assume-unit", "balance_mx=Nm")
    assert _decodes_like_cantools(dbc, out, tmp_path) > 1000


# ---------------------------------------------------------------------------------------
# padding_bit_order.dbc

PADDING_UNITS = ["--assume-unit", "balance_mx=Nm", *[
    a for i in range(1, 5) for a in ("--assume-unit", f"acc{i}=m/s^2")]]
PADDING_MAP = ["--map", "balance_mx=A", "--map", "acc1=C", "--map", "acc2=F",
               "--map", "acc3=H", "--map", "acc4=MSG2.J"]
PADDING_RATES = ["--rate", "MSG0=1000", "--rate", "MSG1=500", "--rate", "MSG2=250"]


def test_padding_bit_order_dbc_big_endian_15_bit_fields_and_64_bit_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    dbc = _real("padding_bit_order.dbc")
    out = tmp_path / "imp"
    err = _refused(capsys, out, str(dbc), *PADDING_MAP, *PADDING_RATES)
    assert "MSG0.A (DAQ channel balance_mx): unknown unit ''" in err
    for msg, sig in (("MSG3", "L"), ("MSG4", "M")):  # 64-bit, big- and little-endian
        err = _refused(capsys, out, str(dbc), *PADDING_MAP[:8], "--map", f"acc4={sig}",
                       *PADDING_UNITS, *PADDING_RATES)
        assert (f"{msg}.{sig} (DAQ channel acc4) is a 64-bit signal; DAQ channels are at "
                "most 32 bits") in err
    stdout = _imported(capsys, out, str(dbc), *PADDING_MAP, *PADDING_UNITS, *PADDING_RATES)
    assert "note: acc4: J taken as m/s^2 (--assume-unit; the DBC says '')" in stdout
    assert "3 messages, bus load 24 % at 1000000 bit/s" in stdout  # 1750 Hz x 135 bits
    layout = json.loads((out / "can_layout.json").read_text())
    sigs = {s["channel"]: s for m in layout["messages"] for s in m["signals"]}
    assert (sigs["balance_mx"]["start_bit"], sigs["balance_mx"]["length"],
            sigs["balance_mx"]["byte_order"], sigs["balance_mx"]["signed"]) == (
        6, 15, "big_endian", False)
    assert (sigs["acc1"]["start_bit"], sigs["acc1"]["byte_order"]) == (38, "big_endian")
    assert (sigs["acc2"]["start_bit"], sigs["acc2"]["byte_order"]) == (1, "little_endian")
    toml = (out / "daq.toml").read_text()
    assert "raw_min = 0\nraw_max = 32767" in toml.split("[daq.balance_mx]")[1]
    assert "raw_min = 0\nraw_max = 15" in toml.split("[daq.acc4]")[1]


def test_padding_bit_order_dbc_import_decodes_bit_exact_with_cantools(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    dbc = _real("padding_bit_order.dbc")
    out = tmp_path / "imp"
    _imported(capsys, out, str(dbc), *PADDING_MAP, *PADDING_UNITS, *PADDING_RATES)
    assert _decodes_like_cantools(dbc, out, tmp_path) > 1000
    # the check can fail: the balance one bit off (start 7, so B's bit) is caught
    path = out / "can_layout.json"
    layout = json.loads(path.read_text())
    layout["messages"][0]["signals"][0]["start_bit"] = 7
    path.write_text(json.dumps(layout))
    with pytest.raises(AssertionError, match=r"A raw \d+ != cantools \d+"):
        _decodes_like_cantools(dbc, out, tmp_path / "off_by_one", n_random=20)


# ---------------------------------------------------------------------------------------
# export of an imported layout: canmatrix reads the cycle time


def test_export_of_a_vehicle_dbc_import_gives_canmatrix_the_cycle_time(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import canmatrix.formats

    dbc = _real("vehicle.dbc")
    out = tmp_path / "imp"
    _imported(capsys, out, str(dbc), *VEHICLE_MAP, "--rate", "RT_DL1MK3_Analog_1=200",
              "--rate", "RT_IMU06_Accel=100", "--rate", "RT_DL1MK3_Accel=3000")
    exported = tmp_path / "daq.dbc"
    code, stdout, err = _sewt(capsys, "dbc", "export", "--config", str(out / "daq.toml"),
                              str(exported))
    assert code == 0, err
    assert "note: RT_DL1MK3_Accel: GenMsgCycleTime 1 ms stands for 3000 Hz" in stdout
    frames = {f.name: f for f in canmatrix.formats.loadp_flat(str(exported)).frames}
    assert {n: f.cycle_time for n, f in frames.items()} == {
        "RT_DL1MK3_Analog_1": 5, "RT_IMU06_Accel": 10, "RT_DL1MK3_Accel": 1}
    assert float(frames["RT_DL1MK3_Accel"].attributes["SewtRateHz"]) == 3000.0
    assert all(f.arbitration_id.extended for f in frames.values())
    original = cantools.database.load_file(str(dbc))
    back = cantools.database.load_file(str(exported), strict=True)
    for name, frame in frames.items():
        assert frame.arbitration_id.id == original.get_message_by_name(name).frame_id
        for sig in back.get_message_by_name(name).signals:  # the lab's bits, in m/s^2 / N*m
            lab = original.get_message_by_name(name).get_signal_by_name(sig.name)
            assert (sig.start, sig.length, sig.byte_order, sig.is_signed) == (
                lab.start, lab.length, lab.byte_order, lab.is_signed)
            assert sig.unit in ("m/s^2", "N*m")


# ---------------------------------------------------------------------------------------
# signed.dbc, floating_point.dbc, fd_test.dbc: what the three above do not have

ANY_UNITS = ["--assume-unit", "balance_mx=Nm", *[
    a for i in range(1, 5) for a in ("--assume-unit", f"acc{i}=m/s^2")]]
SIGNED_MAP = ["--map", "balance_mx=s10big", "--map", "acc1=s3big", "--map", "acc2=s7big",
              "--map", "acc3=s9", "--map", "acc4=s32big", *ANY_UNITS,
              "--rate", "Message378910=1000", "--rate", "Message32big=1000"]


def test_signed_dbc_big_endian_signed_fields_decode_bit_exact_with_cantools(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    dbc = _real("signed.dbc")
    out = tmp_path / "imp"
    err = _refused(capsys, out, str(dbc), *SIGNED_MAP[:8], "--map", "acc4=s33big",
                   *SIGNED_MAP[10:])
    assert "Message33big.s33big (DAQ channel acc4) is a 33-bit signal" in err
    _imported(capsys, out, str(dbc), *SIGNED_MAP)
    layout = json.loads((out / "can_layout.json").read_text())
    assert {(s["byte_order"], s["signed"], s["length"]) for m in layout["messages"]
            for s in m["signals"]} == {("big_endian", True, 10), ("big_endian", True, 3),
                                       ("big_endian", True, 7), ("little_endian", True, 9),
                                       ("big_endian", True, 32)}
    assert "raw_min = -2147483648\nraw_max = 2147483647" in (out / "daq.toml").read_text()
    assert _decodes_like_cantools(dbc, out, tmp_path) > 800  # 2 messages x 400 random


def test_float_can_fd_and_overlapping_signals_are_one_line_refusals(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "imp"
    err = _refused(capsys, out, str(_real("floating_point.dbc")),
                   "--map", "balance_mx=Message2.Signal1", *ANY_UNITS,
                   *[a for i in range(1, 5) for a in ("--map", f"acc{i}=Signal2")])
    assert ("Message2.Signal1 (DAQ channel balance_mx) is a float signal; DAQ channels are "
            "integer counts") in err
    # TestMsg_FDStd: 8 bytes, VFrameFormat StandardCAN_FD — not a frame the target hears
    err = _refused(capsys, out, str(_real("fd_test.dbc")), *ANY_UNITS,
                   "--map", "balance_mx=TestSig_Copy_1", "--map", "acc1=TestSig_Copy_3",
                   "--map", "acc2=TestSig_Copy_2", "--map", "acc3=TestSig_Copy_1",
                   "--map", "acc4=TestSig_Copy_3")
    assert ("message TestMsg_FDStd (DAQ channel acc2) is a CAN FD frame (VFrameFormat); the "
            "target's DAQ receives classic CAN frames only") in err
    # issue_63.dbc: two of its signals overlap; cantools' strict reading says which
    err = _refused(capsys, out, str(_real("issue_63.dbc")), *ANY_UNITS, "--map",
                   "balance_mx=Temp", *[a for i, sig in enumerate(
                       ("RegenFailedCount", "PwrSupply", "DetectionStatus", "HtrRes"), 1)
                       for a in ("--map", f"acc{i}={sig}")])
    assert ("message AFT1PSI2 (DAQ channel balance_mx): The signals HtrRes and MaxRes "
            "are overlapping in message AFT1PSI2.") in err
    err = _refused(capsys, out, str(_real("variable_dlc.dbc")), *ANY_UNITS,
                   "--map", "balance_mx=Signal4", *[
                       a for i in range(1, 5) for a in ("--map", f"acc{i}=Signal{i}")])
    assert "message TestMessage2 (DAQ channel balance_mx) has 10 data bytes" in err


# ---------------------------------------------------------------------------------------
# socialledge.dbc: a plain signal of a multiplexed message

SOCIAL_MAP = ["--map", "balance_mx=SENSOR_SONARS_err_count", "--map", "acc1=MOTOR_CMD_steer",
              "--map", "acc2=MOTOR_STATUS_speed_kph", "--map", "acc3=IO_DEBUG_test_signed",
              "--map", "acc4=IO_DEBUG_test_unsigned", *ANY_UNITS]


def test_socialledge_dbc_plain_signal_of_a_multiplexed_message_decodes_bit_exact(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    dbc = _real("socialledge.dbc")
    out = tmp_path / "imp"
    err = _refused(capsys, out, str(dbc), *SOCIAL_MAP[2:], "--map",
                   "balance_mx=SENSOR_SONARS_left")
    assert "SENSOR_SONARS.SENSOR_SONARS_left (DAQ channel balance_mx) is multiplexed" in err
    stdout = _imported(capsys, out, str(dbc), *SOCIAL_MAP)
    assert "acc2: MOTOR_STATUS_speed_kph taken as m/s^2 (--assume-unit; the DBC says 'kph')" \
        in stdout
    assert cantools.database.load_file(str(dbc)).get_message_by_name(
        "SENSOR_SONARS").is_multiplexed()
    # SENSOR_SONARS (mux 0 and 1 pages), MOTOR_CMD (4-bit signed, offset -5), ...
    assert _decodes_like_cantools(dbc, out, tmp_path) > 1500
