"""Unit conversion onto drilldiag's internal units: bar gauge, L/min, %, seconds.

A unit is named in a mapping file or a LAS curve header. Names are matched case-insensitively, ignoring
spaces, with "³" read as "3" (so "m³/min", "M3/MIN" and "m3/min" are one unit). Each quantity is known from
the canonical column's suffix: ``_bar`` pressure, ``_lpm`` flow, ``_pct`` choke opening, ``time_s`` time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

ATMOSPHERE_BAR = 1.01325
BAR_PER_PSI = 0.0689475729316836  # 6894.757293168 Pa, exact by definition of the pound and inch
LPM_PER_US_GALLON_PER_MIN = 3.785411784  # the US gallon is exactly 231 cubic inches
LPM_PER_BARREL_PER_MIN = 158.987294928  # oilfield barrel: 42 US gallons


@dataclass(frozen=True)
class Linear:
    """value_internal = scale * value + offset."""

    scale: float
    offset: float = 0.0

    def apply(self, values: np.ndarray) -> np.ndarray:
        return np.asarray(values, dtype=float) * self.scale + self.offset


PRESSURE_TO_BAR: dict[str, Linear] = {
    "bar": Linear(1.0),
    "barg": Linear(1.0),
    "bara": Linear(1.0, -ATMOSPHERE_BAR),
    "mbar": Linear(1e-3),
    "psi": Linear(BAR_PER_PSI),
    "psig": Linear(BAR_PER_PSI),
    "psia": Linear(BAR_PER_PSI, -ATMOSPHERE_BAR),
    "pa": Linear(1e-5),
    "kpa": Linear(1e-2),
    "mpa": Linear(10.0),
}

FLOW_TO_LPM: dict[str, Linear] = {
    "l/min": Linear(1.0),
    "lpm": Linear(1.0),
    "l/s": Linear(60.0),
    "lps": Linear(60.0),
    "gpm": Linear(LPM_PER_US_GALLON_PER_MIN),
    "gal/min": Linear(LPM_PER_US_GALLON_PER_MIN),
    "usgpm": Linear(LPM_PER_US_GALLON_PER_MIN),
    "galus/min": Linear(LPM_PER_US_GALLON_PER_MIN),  # WITSML's symbol
    "bbl/min": Linear(LPM_PER_BARREL_PER_MIN),
    "bpm": Linear(LPM_PER_BARREL_PER_MIN),
    "m3/s": Linear(60_000.0),
    "m3/min": Linear(1_000.0),
    "m3/h": Linear(1_000.0 / 60.0),
}

OPENING_TO_PCT: dict[str, Linear] = {
    "%": Linear(1.0),
    "pct": Linear(1.0),
    "percent": Linear(1.0),
    "fraction": Linear(100.0),
}

#: Time units. "iso8601" (alias "datetime") is text, converted to seconds since the first sample.
TIME_TO_S: dict[str, Linear] = {
    "s": Linear(1.0),
    "sec": Linear(1.0),
    "ms": Linear(1e-3),
    "min": Linear(60.0),
    "h": Linear(3600.0),
    "hr": Linear(3600.0),
    "d": Linear(86400.0),
}
TIMESTAMP_UNITS = ("iso8601", "datetime")

#: Quantity of a canonical column, from its name's suffix.
_QUANTITIES: tuple[tuple[str, str, dict[str, Linear]], ...] = (
    ("_bar", "pressure", PRESSURE_TO_BAR),
    ("_lpm", "flow", FLOW_TO_LPM),
    ("_pct", "choke opening", OPENING_TO_PCT),
    ("time_s", "time", TIME_TO_S),
)


def normalize(unit: str) -> str:
    """The lookup key of a unit name: lower case, no spaces, '³' as '3'."""
    return unit.strip().lower().replace(" ", "").replace("³", "3")


def quantity_of(column: str) -> tuple[str, dict[str, Linear]] | None:
    """(quantity name, units table) for a canonical column name, or None when its suffix says nothing."""
    for suffix, quantity, table in _QUANTITIES:
        if column.endswith(suffix):
            return quantity, table
    return None


#: A flow read as percent of its meter's span (a paddle meter's flow-out): L/min only with the span.
PERCENT_UNITS = tuple(name for name, c in OPENING_TO_PCT.items() if c == Linear(1.0))


def is_percent(unit: str) -> bool:
    return normalize(unit) in PERCENT_UNITS


def is_timestamp(unit: str) -> bool:
    return normalize(unit) in TIMESTAMP_UNITS


def conversion(column: str, unit: str) -> Linear | None:
    """The conversion of ``unit`` onto ``column``'s internal unit, or None if the unit is unknown for it.

    Timestamp units are not linear; ask :func:`is_timestamp` first.
    """
    found = quantity_of(column)
    if found is None:
        return None
    return found[1].get(normalize(unit))


def known_units(column: str) -> tuple[str, ...]:
    """Unit names accepted for ``column`` (for error messages)."""
    found = quantity_of(column)
    if found is None:
        return ()
    extra = TIMESTAMP_UNITS if found[0] == "time" else ()
    return (*found[1], *extra)
