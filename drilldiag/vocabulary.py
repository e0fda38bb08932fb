"""The words every layer shares: incident types, magnitude units, detectors and rules, and how a person
reads them. The bottom layer: it imports nothing of drilldiag, so every stage can use it.

The names and units are those of the results contract (docs/contracts.md, the truth file and the event
JSON); the labels are what the CLI table and the dashboard print.
"""

from __future__ import annotations

import math
from typing import Literal

IncidentType = Literal["lost_circulation", "washout", "gas_influx", "bit_plugging", "pack_off"]
INCIDENT_TYPES: tuple[str, ...] = ("lost_circulation", "washout", "gas_influx", "bit_plugging", "pack_off")
#: Unit of each type's magnitude, in the truth files and in the events.
MAGNITUDE_UNITS: dict[str, str] = {
    "lost_circulation": "lpm",
    "washout": "lpm",
    "gas_influx": "lpm",
    "bit_plugging": "fraction",
    "pack_off": "bar",
}
#: Incident types whose position along the annulus is localized (eq. 20-22).
LOCALIZED_TYPES: tuple[str, ...] = ("lost_circulation", "washout", "pack_off")

#: q_ref of the scaled friction parameters: θ_d, θ_b, θ_a, θ_a,i read as the friction pressure loss in
#: bar at 1000 L/min (a mid-range rig flow, so the scaled parameters are of order one bar).
REFERENCE_FLOW_LPM = 1000.0

#: The detection statistics a run may alarm on (eq. 14; the paper's Gaussian comparison; per channel).
DETECTORS: tuple[str, ...] = ("t", "gaussian", "univariate")
#: Isolation rules: best t log-likelihood along each signature, or the paper's eq. 19.
ISOLATION_RULES: tuple[str, ...] = ("likelihood", "paper")
#: Signature directions: derived from a flow split (physics), or eq. 17 and 22 as printed (paper).
SIGNATURE_SETS: tuple[str, ...] = ("physics", "paper")
#: Thresholds: Weibull at P_FA (eq. 23-25 corrected), or calibrated to a rate of false alarms per hour.
THRESHOLD_METHODS: tuple[str, ...] = ("weibull", "rate")

TYPE_LABELS: dict[str, str] = {
    "lost_circulation": "lost circulation",
    "washout": "drillstring washout",
    "gas_influx": "gas influx",
    "bit_plugging": "bit plugging",
    "pack_off": "pack-off",
}
UNIT_LABELS: dict[str, str] = {"lpm": "L/min", "fraction": "of nozzle area", "bar": "bar", "": ""}
#: The detectors as reports, plots and the dashboard name them.
DETECTOR_LABELS: dict[str, str] = {
    "t": "t-GLRT (whitened)",
    "gaussian": "Gaussian GLRT (raw)",
    "univariate": "univariate Gaussian",
}
#: The statistic each detector alarms on: the key of its threshold in a calibration, and (with "g_")
#: its column in a diagnosis's statistics; the univariate detector has one per channel ("det_uni_<channel>").
DETECTION_STATISTICS: dict[str, str] = {"t": "det_t", "gaussian": "det_gauss", "univariate": "det_uni"}


def type_label(kind: str) -> str:
    """An incident type as a person reads it ("lost circulation"); an unknown one spelled out."""
    return TYPE_LABELS.get(kind, kind.replace("_", " ") or "unclassified")


def unit_label(unit: str) -> str:
    return UNIT_LABELS.get(unit, unit)


def format_magnitude(value: float | None, unit: str) -> str:
    """A magnitude with its unit: flows to the L/min, fractions (of the bit's nozzle area) as percent."""
    if value is None or not math.isfinite(value):
        return "-"
    if unit == "fraction":
        return f"{100 * value:.0f} % {UNIT_LABELS['fraction']}"
    number = f"{value:.0f}" if abs(value) >= 100 else f"{value:.3g}"
    return f"{number} {unit_label(unit)}".strip()


def format_duration(seconds: float) -> str:
    """A length of time as a person says it: "35 s", "4 min 10 s", "2 h 05 min"."""
    s = max(0, round(seconds))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60} s" if s % 60 else f"{s // 60} min"
    return f"{s // 3600} h {s // 60 % 60:02d} min"


def format_clock(seconds: float) -> str:
    """h:mm:ss since the log's start, the way an operator reads a time on the rig."""
    s = max(0, round(seconds))
    return f"{s // 3600:d}:{s // 60 % 60:02d}:{s % 60:02d}"
