"""Units of a lab's DBC signals against the DAQ channels' units (N*m, m/s^2).

A DBC unit is a free string. The spellings below are recognised and converted with an
exact factor (g is the standard gravity 9.80665 m/s^2, ISO 80000-3); anything else is
refused unless the operator states the unit (`--assume-unit CHANNEL=UNIT`).
"""

from __future__ import annotations

from sewt.errors import UserError

G0_M_S2 = 9.80665  # standard gravity, exact by definition

# channel unit -> {normalised DBC spelling: factor to the channel unit}
_FACTORS: dict[str, dict[str, float]] = {
    "N*m": {"n*m": 1.0, "nm": 1.0, "newton*m": 1.0, "newtonmeter": 1.0, "newtonmetre": 1.0,
            "kn*m": 1e3, "knm": 1e3, "n*cm": 1e-2, "ncm": 1e-2, "n*mm": 1e-3, "nmm": 1e-3},
    "m/s^2": {"m/s^2": 1.0, "m/s2": 1.0, "m/s/s": 1.0, "ms^-2": 1.0, "m*s^-2": 1.0,
              "mps2": 1.0, "m/(s^2)": 1.0, "g": G0_M_S2, "gn": G0_M_S2, "g0": G0_M_S2,
              "mg": 1e-3 * G0_M_S2},
}


def _normalise(unit: str) -> str:
    text = unit.strip().replace("·", "*").replace("⋅", "*").replace("²", "^2")
    return text.replace(" ", "").replace(".", "*").lower()


def factor(unit: str, channel_unit: str, where: str) -> float:
    """The factor that takes a value in `unit` to `channel_unit`; UserError (one line,
    both units named) if it is unknown or of another quantity."""
    n = _normalise(unit)
    table = _FACTORS.get(channel_unit, {})
    if n in table:
        return table[n]
    for other, t in _FACTORS.items():
        if n in t:
            raise UserError(f"{where}: unit '{unit}' is not convertible to the channel's "
                            f"'{channel_unit}' (it is a unit of {other})")
    raise UserError(f"{where}: unknown unit '{unit}' (the channel is in '{channel_unit}'); "
                    f"state it with --assume-unit CHANNEL=UNIT (known: "
                    f"{', '.join(sorted(table))})")
