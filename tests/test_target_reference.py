"""The end-to-end reference itself (codegen/target_reference.py), on hand-worked cases:
it is what the target is held to, so its own stages must say what the design says."""

from __future__ import annotations

import math

import can

from sewt.codegen.config import Config
from sewt.codegen.interfaces import build_interfaces
from sewt.codegen.target_reference import (
    DaqMean,
    FlapLimits,
    decode_cannelloni,
    params_sha256,
    pwm_pulses,
)
from sewt.host.can_udp import encode_datagram
from sewt.host.target_lockstep import daq_frames


def test_cannelloni_frames_decode_as_sent() -> None:
    msgs = [can.Message(arbitration_id=0x100, data=b"\x01\x02", is_extended_id=False),
            can.Message(arbitration_id=0x1ABCDE, data=bytes(8), is_extended_id=True)]
    frames = decode_cannelloni(encode_datagram(msgs, 7))
    assert [(f.can_id, f.extended, f.data) for f in frames] == [
        (0x100, False, b"\x01\x02"), (0x1ABCDE, True, bytes(8))]
    assert decode_cannelloni(encode_datagram(msgs, 7)[:-1]) == []  # truncated: nothing


def test_step_mean_is_sum_over_count_and_held_when_nothing_arrived() -> None:
    daq = build_interfaces(Config()).can
    mean = DaqMean(daq)
    raw = {"balance_mx": 0, "acc1": 0, "acc2": 0, "acc3": 0, "acc4": 0}
    for v in (-1, -2):  # uneven: -1.5, not -1 (integer division) nor -2 (last sample)
        for m in daq_frames(daq, {**raw, "balance_mx": v, "acc3": 3 * v}):
            for f in decode_cannelloni(encode_datagram([m], 0)):
                mean.receive(f)
    got = mean.step()
    assert got["balance_mx"] == -1.5 and got["acc3"] == -4.5 and got["acc1"] == 0.0
    assert mean.step() == got  # nothing arrived: held
    for v in (1, 1, 2):
        for m in daq_frames(daq, {**raw, "acc2": v}):
            for f in decode_cannelloni(encode_datagram([m], 0)):
                mean.receive(f)
    got = mean.step()
    assert got["acc2"] == 4 / 3 and got["balance_mx"] == 0.0


def test_limits_slew_then_saturate_and_hold_on_nan() -> None:
    lim = FlapLimits(limit_rad=0.25, step_rad=0.1)
    assert lim.apply([1.0, -1.0, 0.05, math.nan]) == [0.1, -0.1, 0.05, 0.0]
    assert lim.apply([1.0, -1.0, 0.05, 0.0]) == [0.2, -0.2, 0.05, 0.0]
    assert lim.apply([1.0, -1.0, 0.05, 0.0]) == [0.25, -0.25, 0.05, 0.0]  # the angle limit
    assert lim.neutral() == [0.0] * 4 and lim.prev_rad == [0.0] * 4


def test_pwm_pulses_round_half_up_and_clamp_per_channel() -> None:
    from sewt.codegen.chain import build_definitions

    cfg = Config.model_validate({"pwm": {"neutral_ns": [760000.0, 760000.5, 760000.0, 760000.0],
                                         "direction": [1, -1, 1, 1]}})
    defs = build_definitions(cfg)
    gain = cfg.pwm.gain_ns_per_rad[0]
    assert pwm_pulses(defs, [0.0, 0.0, 1.0, -1.0]) == [
        760000, 760001, 1120000, 400000]  # .5 rounds up; beyond the range: clamped
    assert pwm_pulses(defs, [0.1, 0.1, 0.0, 0.0])[:2] == [
        math.floor(760000 + gain * 0.1 + 0.5), math.floor(760000.5 - gain * 0.1 + 0.5)]


def test_params_hash_matches_the_generated_manifest(default_lib) -> None:
    from sewt.codegen.generate import params_sha256 as generated

    model = default_lib.defs.model
    assert params_sha256([p.name for p in model.params], model.param_values()) == \
        generated(model)
