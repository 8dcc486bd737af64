"""Fault campaign, property-based: whatever the inputs (NaN, ±inf, huge, denormal), the
flap outputs stay inside their limits and slew, and the supervisor ends in a safe state.

The hand-written C (flap limiter, supervisor) is compiled with the pinned flags into a
small library (tests/supervisor_ffi.py) and driven through cffi; hypothesis generates the
input sequences.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import supervisor_ffi
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

LIMIT, RATE, TS = math.radians(15.0), math.radians(500.0), 0.001
STEP = RATE * TS
ANY_FLOAT = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.sampled_from([math.nan, math.inf, -math.inf, 5e-324, -5e-324, 1e308, -1e308, 0.0,
                     -0.0, LIMIT, -LIMIT, LIMIT + 1e-16]),
)
FAST = settings(max_examples=300, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module")
def c(tmp_path_factory: pytest.TempPathFactory):
    return supervisor_ffi.build(tmp_path_factory.mktemp("props"))


@FAST
@given(st.lists(st.lists(ANY_FLOAT, min_size=4, max_size=4), min_size=1, max_size=60))
def test_flap_limiter_output_is_finite_limited_and_slew_limited(c, commands) -> None:
    ffi, lib = c
    f = ffi.new("flap_limits_t *")
    lib.flap_limits_initialize(f, LIMIT, RATE, TS)
    prev = np.zeros(4)
    for cmd in commands:
        buf = ffi.new("double[4]", cmd)
        lib.flap_limits_apply(f, buf)
        out = np.array(list(buf))
        assert np.all(np.isfinite(out)), (cmd, out)
        assert np.all(np.abs(out) <= LIMIT), (cmd, out)
        assert np.all(np.abs(out - prev) <= STEP * (1 + 1e-12)), (cmd, out, prev)
        prev = out


@FAST
@given(st.lists(st.lists(st.floats(-LIMIT / 2, LIMIT / 2), min_size=4, max_size=4),
                min_size=1, max_size=30))
def test_flap_limiter_passes_a_well_behaved_command_bit_for_bit(c, commands) -> None:
    ffi, lib = c
    f = ffi.new("flap_limits_t *")
    lib.flap_limits_initialize(f, LIMIT, RATE, TS)
    prev = np.zeros(4)
    for cmd in commands:
        # keep the command inside the slew from the previous output
        cmd = list(prev + np.clip(np.array(cmd) - prev, -STEP, STEP))
        buf = ffi.new("double[4]", cmd)
        lib.flap_limits_apply(f, buf)
        assert list(buf) == cmd
        prev = np.array(cmd)


SUP_FIELDS = ["daq_fresh", "inputs_finite", "inputs_in_range", "overrun_limit", "pwm_ok",
              "params_match", "ctrl_enabled", "flaps_at_zero", "arm_request",
              "disarm_request", "ack_request", "host_link_lost", "step_gap", "watchdog_tripped",
              "daq_integrity", "model_state_bad"]


def healthy(k: dict[str, bool]) -> bool:
    """No fault cause present (what ARMED/ACTIVE must see, and `ack` needs)."""
    return (k["daq_fresh"] and k["inputs_finite"] and k["inputs_in_range"]
            and not k["overrun_limit"] and k["pwm_ok"] and not k["host_link_lost"]
            and not k["step_gap"] and not k["watchdog_tripped"] and not k["daq_integrity"])


@FAST
@given(st.lists(st.fixed_dictionaries({k: st.booleans() for k in SUP_FIELDS}), min_size=1,
                max_size=80))
def test_supervisor_moves_flaps_only_when_healthy_and_armed(c, steps) -> None:
    ffi, lib = c
    s = ffi.new("supervisor_t *")
    lib.supervisor_initialize(s)
    lib.supervisor_boot_done(s)
    names = {int(getattr(lib, n)): n for n in ("SUP_BOOT", "SUP_DISARMED", "SUP_ARMED",
                                               "SUP_ACTIVE", "SUP_FAULT")}
    for k in steps:
        before = names[int(s.state)]
        inp = ffi.new("sup_inputs_t *", k)
        state = names[int(lib.supervisor_step(s, inp))]
        follows = bool(lib.supervisor_flaps_follow_model(s))
        assert follows == (state == "SUP_ACTIVE")
        if follows:
            assert healthy(k), (k, before, state)  # never follow the model through a fault
        if before in ("SUP_ARMED", "SUP_ACTIVE") and not healthy(k):
            assert state == "SUP_FAULT", (k, before, state)
        if before == "SUP_FAULT" and state != "SUP_FAULT":
            assert k["ack_request"] and healthy(k), (k, state)  # latched until acknowledged
        if before == "SUP_DISARMED" and state in ("SUP_ARMED", "SUP_ACTIVE"):
            assert k["arm_request"] and healthy(k) and k["params_match"], k
            assert not k["model_state_bad"], k  # arming checks the model's states too


def test_host_names_of_states_and_faults_are_the_targets(c) -> None:
    """host/link.py's STATES/FAULTS come from supervisor.h; the C name functions agree."""
    from sewt.host.link import FAULTS, STATES

    ffi, lib = c
    for i, name in enumerate(STATES):
        assert ffi.string(lib.supervisor_state_name(i)).decode() == name
    buf = ffi.new("char[64]")
    for bit, name in enumerate(FAULTS):
        assert ffi.string(lib.supervisor_fault_names(1 << bit, buf, 64)).decode() == name
    assert ffi.string(lib.supervisor_fault_names(1 << len(FAULTS), buf, 64)) == b"none"


@FAST
@given(st.lists(st.lists(ANY_FLOAT, min_size=8, max_size=8), min_size=1, max_size=40))
def test_generated_model_then_limiter_then_pwm_map_never_leave_the_servo_range(
    c, default_lib, rows
) -> None:
    """The whole output path with garbage in: the model may produce anything, the limiter
    and the PWM map still keep every pulse inside [min_ns, max_ns] and finite."""
    ffi, lib = c
    model, pwm = default_lib.instance("model"), default_lib.instance("pwm_map")
    f = ffi.new("flap_limits_t *")
    lib.flap_limits_initialize(f, LIMIT, RATE, TS)
    flaps = model.run(np.array(rows))[:, :4]
    for cmd in flaps:
        buf = ffi.new("double[4]", list(cmd))
        lib.flap_limits_apply(f, buf)
        pulses = pwm.step(list(buf))
        assert np.all(np.isfinite(pulses))
        assert np.all((pulses >= 400000) & (pulses <= 1120000)), pulses
