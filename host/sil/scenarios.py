"""The paper's three validation scenarios (§6, Figs. 11–14) and the engagement scenario 4
as time functions."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sewt.errors import UserError

DEG = math.pi / 180.0


@dataclass(frozen=True)
class Scenario:
    number: int
    title: str
    duration_s: float
    stick: Callable[[float], float]        # rad/s
    gust: Callable[[float], float]         # m/s
    ctrl_enable: Callable[[float], float]  # 0/1
    gla_enable: Callable[[float], float]   # 0/1
    t_switch_s: float = 0.0                # scenario 3: controller switched on
    gust_frequency_hz: float = 0.0
    stick_on_s: float = 0.0
    stick_off_s: float = 0.0
    t_engage_s: float = 0.0                # scenario 4: controller engaged
    settled_s: float = 0.0                 # from here on the flaps should be at rest
    # added to what the sensors measure (balance M_x [N·m], acc1..4 [m/s²]) before the DAQ
    sensor_bias: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)


def _on(_: float) -> float:
    return 1.0


def _zero(_: float) -> float:
    return 0.0


# The controller is engaged at t = 0; the maneuvers start once its fade-in (at most
# engagement.stick_fade_s, 3 s) is over, as a test engineer engages and waits.
MANEUVER_START_S = 3.0


def full_stick(rate_deg_s: float = 15.0, t_on: float = MANEUVER_START_S,
               t_release: float = 14.0, duration: float = 26.0) -> Scenario:
    """Fig. 11: full right stick (15°/s) from 3 s until released at 14 s (the paper's Φ
    passes 35° at about 6 s and the stick is released at about 14 s)."""
    def stick(t: float) -> float:
        return rate_deg_s * DEG if t_on <= t < t_release else 0.0
    return Scenario(1, "full right stick and release", duration, stick, _zero, _on, _on,
                    stick_on_s=t_on, stick_off_s=t_release, settled_s=t_release + 8.0)


# (start s, end s, stick °/s): right, hold, left through zero, hold, right, back to zero
_ALTERNATING = [
    (3.0, 4.8, 15.0), (6.0, 9.6, -15.0), (12.0, 14.0, 10.0),
    (15.0, 17.0, 15.0), (18.5, 21.0, -15.0), (22.0, 24.0, 7.25),
]


def _slewed(segments: list[tuple[float, float, float]], duration: float,
            slew_deg_s2: float, dt: float = 0.001) -> Callable[[float], float]:
    """Piecewise-constant stick targets moved at a finite slew (a hand on a stick)."""
    n = round(duration / dt) + 1
    out = np.zeros(n)
    value = 0.0
    for k in range(n):
        t = k * dt
        target = next((r for a, b, r in segments if a <= t < b), 0.0)
        value += float(np.clip(target - value, -slew_deg_s2 * dt, slew_deg_s2 * dt))
        out[k] = value * DEG
    return lambda t: float(out[min(max(round(t / dt), 0), n - 1)])


def alternating(duration: float = 30.0, slew_deg_s2: float = 60.0) -> Scenario:
    """Fig. 12: alternating left-right stick with returns to zero, staying within ±35°.
    The stick moves at 60 °/s² (full deflection in a quarter second); 6 s of released stick
    at the end show whether the loop comes to rest."""
    stick = _slewed(_ALTERNATING, duration, slew_deg_s2)
    return Scenario(2, "alternating left-right stick", duration, stick, _zero, _on, _on,
                    stick_on_s=_ALTERNATING[0][0], stick_off_s=_ALTERNATING[-1][1],
                    settled_s=_ALTERNATING[-1][1] + 4.0)


def harmonic_gust(amplitude_m_s: float, frequency_hz: float = 8.5, t_switch: float = 6.0,
                  duration: float = 14.0, ramp_s: float = 1.0) -> Scenario:
    """Figs. 13–14: harmonic gust near the first bending mode, stick zero; the integrated
    controller (tracking and GLA) is switched on at t_switch. The gust generator runs up
    over `ramp_s` (raised cosine), so that the uncontrolled aircraft does not drift in roll
    from a start-up transient before the controller is switched on."""
    def gust(t: float) -> float:
        env = 0.5 - 0.5 * math.cos(math.pi * min(max(t / ramp_s, 0.0), 1.0))
        return env * amplitude_m_s * math.sin(2 * math.pi * frequency_hz * t)

    def enabled(t: float) -> float:
        return 1.0 if t >= t_switch else 0.0
    return Scenario(3, f"{frequency_hz:g} Hz harmonic gust, controller on at {t_switch:g} s",
                    duration, _zero, gust, enabled, enabled, t_switch_s=t_switch,
                    gust_frequency_hz=frequency_hz)


ENGAGE_BIAS = (1.0, 0.5, -0.5, 0.5, -0.5)  # N·m, m/s²: a balance and accelerometers off zero


def engagement(gust_amplitude_m_s: float, frequency_hz: float = 8.5, t_engage: float = 20.0,
               duration: float = 26.0, stick_deg_s: float = 15.0) -> Scenario:
    """Bumpless engagement (issue 10): 20 s not engaged (disarmed or controller off: the model
    sees ctrl_enable = 0 either way) with biased sensors (ENGAGE_BIAS), the harmonic gust
    running and the stick held fully deflected; then the controller and GLA are engaged
    together. The gust is half the wing file's amplitude: its steady GLA flap (≈ 2.4°) then
    leaves half of the 5° budget to the engagement itself, instead of GLA alone filling it."""
    gust = harmonic_gust(0.5 * gust_amplitude_m_s, frequency_hz, t_engage, duration)

    def stick(t: float) -> float:
        return stick_deg_s * DEG if t >= 0.5 else 0.0
    return Scenario(4, f"engage at {t_engage:g} s with biased sensors, {frequency_hz:g} Hz gust "
                    f"and the stick at {stick_deg_s:g} °/s", duration, stick, gust.gust,
                    gust.ctrl_enable, gust.gla_enable, gust_frequency_hz=frequency_hz,
                    t_engage_s=t_engage, sensor_bias=ENGAGE_BIAS)


def get(number: int, gust_amplitude_m_s: float, gust_frequency_hz: float = 8.5) -> Scenario:
    if number == 1:
        return full_stick()
    if number == 2:
        return alternating()
    if number == 3:
        return harmonic_gust(gust_amplitude_m_s, gust_frequency_hz)
    if number == 4:
        return engagement(gust_amplitude_m_s, gust_frequency_hz)
    raise UserError(f"scenario {number}: expected 1, 2, 3 or 4")
