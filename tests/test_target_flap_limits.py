"""The last word on the flaps (target_c/flap_limits.c), driven by a controller that
misbehaves on purpose: jumps, beyond-limit commands, NaN. The generated model limits
itself already, so in the real chain this code only ever passes commands through; here it
must prove it would hold the limits if the model did not."""

from __future__ import annotations

import math
import subprocess
from pathlib import Path

import numpy as np

from sewt.codegen.build import PINNED_CFLAGS
from sewt.paths import TARGET_C

HARNESS = r"""
#include <stdio.h>
#include <stdlib.h>
#include "flap_limits.h"

int main(int argc, char **argv)
{
    flap_limits_t f;
    flap_limits_initialize(&f, strtod(argv[1], NULL), strtod(argv[2], NULL), 1e-3);
    double cmd[4];
    char line[512];
    while (fgets(line, sizeof line, stdin)) {
        if (line[0] == 'N') {
            flap_limits_neutral(&f, cmd);
        } else {
            sscanf(line, "%la %la %la %la", &cmd[0], &cmd[1], &cmd[2], &cmd[3]);
            flap_limits_apply(&f, cmd);
        }
        printf("%a %a %a %a\n", cmd[0], cmd[1], cmd[2], cmd[3]);
    }
    (void)argc;
    return 0;
}
"""
LIMIT = 15 * math.pi / 180
RATE = 500 * math.pi / 180


def _run(tmp: Path, rows: list[list[float] | str]) -> np.ndarray:
    src = tmp / "h.c"
    src.write_text(HARNESS)
    exe = tmp / "h"
    subprocess.run(["cc", *PINNED_CFLAGS, f"-I{TARGET_C}", str(src),
                    str(TARGET_C / "flap_limits.c"), "-lm", "-o", str(exe)], check=True)
    text = "\n".join(r if isinstance(r, str) else " ".join(float(v).hex() for v in r)
                     for r in rows)
    out = subprocess.run([str(exe), repr(LIMIT), repr(RATE)], input=text + "\n", text=True,
                         capture_output=True, check=True).stdout.splitlines()
    return np.array([[float.fromhex(v) for v in ln.split()] for ln in out])


def test_misbehaving_commands_are_held_to_limit_and_slew(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    cmds: list[list[float] | str] = [list(rng.uniform(-2, 2, 4)) for _ in range(3000)]
    cmds[100] = [math.nan, math.inf, -math.inf, 0.1]
    cmds[2000] = "N"
    out = _run(tmp_path, cmds)
    step = RATE * 1e-3
    assert np.all(np.abs(out) <= LIMIT)
    prev = np.zeros(4)
    for k, row in enumerate(out):
        if cmds[k] == "N":
            assert np.all(row == 0.0)  # neutral at once, no ramp
        else:
            assert np.all(np.abs(row - prev) <= step * (1 + 1e-12)), k
        prev = row
    assert np.all(np.isfinite(out))
    assert out[100, 0] == out[99, 0]  # NaN: held where it was
    assert out[100, 1] == min(out[99, 1] + step, LIMIT)  # ±inf: one slew step that way
    assert out[100, 2] == max(out[99, 2] - step, -LIMIT)


def test_commands_inside_the_limits_pass_bit_for_bit(tmp_path: Path) -> None:
    rng = np.random.default_rng(4)
    step = RATE * 1e-3
    x = np.zeros(4)
    cmds = []
    for _ in range(3000):  # a well-behaved command: inside both limits
        x = np.clip(x + rng.uniform(-step, step, 4) * 0.999, -LIMIT, LIMIT)
        cmds.append(list(x))
    out = _run(tmp_path, cmds)  # type: ignore[arg-type]
    assert out.view(np.int64).tolist() == np.array(cmds).view(np.int64).tolist()


# ---- the limits inside the built sewt-target (issue 17; issue 9 §5) -------------------------

def test_the_executable_holds_the_configured_limits_in_si_units(default_lib, default_layout):
    """Read back from the ELF symbols, not from the generated header: a limit rendered in
    degrees (15 'rad') or a rate off by a unit is caught here."""
    from sewt.codegen.build_target import build_target
    from sewt.host.target_proof import limits_in_executable

    exe = build_target(default_layout.gen, default_layout.root, "cc")
    c = default_lib.defs.config.inner_loop
    got = limits_in_executable(exe)
    assert got["sewt_target_flap_limit_rad"].hex() == math.radians(c.flap_limit_deg).hex()
    assert (got["sewt_target_flap_rate_limit_rad_s"].hex()
            == math.radians(c.flap_rate_limit_deg_s).hex())


def test_model_calibrated_to_30_deg_is_clipped_to_15_deg_at_the_servo(default_lib,
                                                                        default_layout):
    """The model's flap limit written over XCP to the top of its range (30°), its slew 4x
    faster: every channel's command goes beyond 15°, and the C limiter holds each one at
    exactly the configured ±15° and 500 °/s — in the PWM datagram the servo receives."""
    from sewt.codegen.build_target import build_target
    from sewt.codegen.target_reference import pwm_pulses
    from sewt.host.target_proof import Run, TraceRow, calibrated_limits, random_run, run_one

    exe = build_target(default_layout.gen, default_layout.root, "cc")
    defs = default_lib.defs
    limits = calibrated_limits(defs)
    assert limits["flap_limit_rad"] == 30 * math.pi / 180
    trace: list[TraceRow] = []
    run = Run("drive past the limits", random_run(defs, 3000, np.random.default_rng(5)), limits)
    res = run_one(exe, defs, run, seed=5, trace=trace)
    assert res.mismatch is None, res.mismatch.describe()
    lim = math.radians(defs.config.inner_loop.flap_limit_deg)
    step = math.radians(defs.config.inner_loop.flap_rate_limit_deg_s) * defs.config.timing.ts_s
    active = np.array([r.target.state == "ACTIVE" for r in trace])
    cmd = np.array([r.target.outputs[:4] for r in trace])[active]
    every = np.array([r.target.flap_rad for r in trace])
    flap = every[active]
    moves = np.abs(np.diff(every, axis=0))[active[1:]]  # into an ACTIVE step (neutral: at once)
    pulse = np.array([r.pulse_ns for r in trace])
    edge = np.array([pwm_pulses(defs, [s * lim] * 4) for s in (-1.0, 1.0)])
    for ch in range(4):
        assert np.abs(cmd[:, ch]).max() > lim, f"flap {ch + 1}: the model never went past 15°"
        assert np.abs(flap[:, ch]).max() == lim, f"flap {ch + 1}: not held at exactly 15°"
        assert moves[:, ch].max() <= step * (1 + 1e-12), f"flap {ch + 1}: faster than the slew"
        lo, hi = sorted(edge[:, ch])
        assert lo <= pulse[:, ch].min() and pulse[:, ch].max() <= hi, f"servo {ch + 1}"
