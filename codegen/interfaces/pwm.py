"""PWM channels of the four flap servos, from `[pwm]` and the flap limits of `[inner_loop]`.

The pulse numbers are the config's — the same the `pwm_map` block turns into parameters —
so the channel table on the target and the model cannot disagree. Chip and channel say
where the servo sits in sysfs (`pwmchip<chip>/pwm<channel>`); the target can override the
chip at run time.
"""

from __future__ import annotations

from dataclasses import dataclass

from sewt.codegen.config import DEG, Config
from sewt.errors import UserError

STANDARD_SERVO_NS = (1_000_000, 2_000_000)


@dataclass(frozen=True)
class PwmChannel:
    name: str  # flapN
    chip: int
    channel: int
    frequency_hz: float
    neutral_ns: float
    min_ns: float
    max_ns: float
    direction: int
    gain_ns_per_rad: float  # magnitude; the sign is `direction`
    flap_limit_rad: float
    slew_limit_rad_s: float

    @property
    def period_ns(self) -> int:
        return round(1e9 / self.frequency_hz)


def build_pwm_channels(cfg: Config, chip: int = 0) -> list[PwmChannel]:
    w = cfg.pwm
    channels = [
        PwmChannel(
            name=f"flap{i + 1}", chip=chip, channel=i, frequency_hz=w.frequency_hz,
            neutral_ns=w.neutral_ns[i], min_ns=w.min_ns[i], max_ns=w.max_ns[i],
            direction=w.direction[i], gain_ns_per_rad=w.gain_ns_per_rad[i],
            flap_limit_rad=cfg.inner_loop.flap_limit_deg * DEG,
            slew_limit_rad_s=cfg.inner_loop.flap_rate_limit_deg_s * DEG,
        )
        for i in range(4)
    ]
    validate_pwm(channels)
    return channels


def validate_pwm(channels: list[PwmChannel]) -> None:
    """Raise UserError naming the channel on the first channel that cannot work."""
    seen: dict[tuple[int, int], str] = {}
    for c in channels:
        period = 1e9 / c.frequency_hz
        if c.direction not in (1, -1):
            raise UserError(f"PWM {c.name}: direction must be 1 or -1, got {c.direction}")
        if not c.min_ns < c.neutral_ns < c.max_ns:
            raise UserError(f"PWM {c.name}: need min_ns < neutral_ns < max_ns "
                            f"(got {c.min_ns:.0f}, {c.neutral_ns:.0f}, {c.max_ns:.0f})")
        if c.min_ns <= 0 or c.max_ns >= period:
            hint = ""
            if period <= STANDARD_SERVO_NS[1]:
                hint = (f"; standard 1000–2000 µs servo pulses do not fit at "
                        f"{c.frequency_hz:g} Hz, use narrow-pulse servos (centre ≈ 760 µs)")
            raise UserError(
                f"PWM {c.name}: pulse range {c.min_ns / 1e3:.0f}–{c.max_ns / 1e3:.0f} µs does not "
                f"fit the {period / 1e3:.0f} µs period at {c.frequency_hz:g} Hz{hint}"
            )
        if not c.gain_ns_per_rad > 0:
            raise UserError(f"PWM {c.name}: gain_ns_per_rad must be positive")
        key = (c.chip, c.channel)
        if key in seen:
            raise UserError(
                f"PWM {c.name}: pwmchip{c.chip}/pwm{c.channel} also used by {seen[key]}"
            )
        seen[key] = c.name
