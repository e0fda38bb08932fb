"""Names, units and colours shared by every view, so an event type looks the same everywhere."""

from __future__ import annotations

import math

#: Okabe-Ito colours (readable with the common colour-vision deficiencies), one per incident type.
EVENT_COLOURS: dict[str, str] = {
    "lost_circulation": "#E69F00",
    "washout": "#0072B2",
    "gas_influx": "#009E73",
    "bit_plugging": "#CC79A7",
    "pack_off": "#D55E00",
}
EVENT_NAMES: dict[str, str] = {
    "lost_circulation": "Lost circulation",
    "washout": "Drillstring washout",
    "gas_influx": "Gas influx",
    "bit_plugging": "Bit plugging",
    "pack_off": "Pack-off",
}
UNKNOWN_EVENT_COLOUR = "#7F7F7F"
MEASURED_COLOUR = "#555555"
ESTIMATED_COLOUR = "#0072B2"
BAND_COLOUR = "rgba(0, 114, 178, 0.15)"
NOT_MONITORING_COLOUR = "rgba(120, 120, 120, 0.12)"
UNIT_NAMES: dict[str, str] = {"lpm": "L/min", "bar": "bar", "": ""}


def event_colour(kind: str) -> str:
    return EVENT_COLOURS.get(kind, UNKNOWN_EVENT_COLOUR)


def event_name(kind: str) -> str:
    return EVENT_NAMES.get(kind, kind.replace("_", " ").capitalize() or "Unclassified")


def unit_name(unit: str) -> str:
    return UNIT_NAMES.get(unit, unit)


def magnitude(value: float | None, unit: str) -> str:
    """An event's magnitude with its unit; fractions (e.g. of the bit's nozzle area) as percent."""
    if value is None or not math.isfinite(value):
        return "-"
    if unit == "fraction":
        return f"{100 * value:.3g} %"
    return f"{value:.3g} {unit_name(unit)}".strip()


def clock(seconds: float) -> str:
    """hh:mm:ss since the log's start, the way an operator reads a time on the rig."""
    s = max(0, round(seconds))
    return f"{s // 3600:02d}:{s % 3600 // 60:02d}:{s % 60:02d}"
