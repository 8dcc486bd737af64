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
    "N*m": {"N*m": 1.0, "Nm": 1.0, "kN*m": 1e3, "kNm": 1e3, "N*cm": 1e-2, "Ncm": 1e-2,
            "N*mm": 1e-3, "Nmm": 1e-3},
    "m/s^2": {"m/s^2": 1.0, "m/s2": 1.0, "m/s/s": 1.0, "m*s^-2": 1.0, "ms^-2": 1.0,
              "mps2": 1.0, "g": G0_M_S2, "gn": G0_M_S2, "mg": 1e-3 * G0_M_S2},
}
# looked up case-folded ("Nm", "NM", "nm"; "G" is g)
_FOLDED = {ch: {k.lower(): v for k, v in t.items()} for ch, t in _FACTORS.items()}


def _normalise(unit: str) -> str:
    text = unit.strip().replace("·", "*").replace("⋅", "*").replace("²", "^2")
    return text.replace(" ", "").replace(".", "*").lower()


def factor(unit: str, channel_unit: str, where: str) -> float:
    """The factor that takes a value in `unit` to `channel_unit`; UserError (one line,
    both units named) if it is unknown or of another quantity."""
    n = _normalise(unit)
    table = _FOLDED.get(channel_unit, {})
    if n in table:
        return table[n]
    for other, t in _FOLDED.items():
        if n in t:
            raise UserError(f"{where}: unit '{unit}' is not convertible to the channel's "
                            f"'{channel_unit}' (it is a unit of {other})")
    raise UserError(f"{where}: unknown unit '{unit}' (the channel is in '{channel_unit}'); "
                    f"state it with --assume-unit CHANNEL=UNIT (known: "
                    f"{', '.join(_FACTORS.get(channel_unit, {}))})")
