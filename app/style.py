"""Colours shared by every view, and the display vocabulary of drilldiag.vocabulary set as headings, so an
event type looks and reads the same in every view, in the CLI and in the report."""

from __future__ import annotations

from drilldiag.vocabulary import DETECTION_STATISTICS, DETECTORS, type_label

#: Okabe-Ito colours (readable with the common colour-vision deficiencies), one per incident type.
EVENT_COLOURS: dict[str, str] = {
    "lost_circulation": "#E69F00",
    "washout": "#0072B2",
    "gas_influx": "#009E73",
    "bit_plugging": "#CC79A7",
    "pack_off": "#D55E00",
}
UNKNOWN_EVENT_COLOUR = "#7F7F7F"
MEASURED_COLOUR = "#555555"
ESTIMATED_COLOUR = "#0072B2"
BAND_COLOUR = "rgba(0, 114, 178, 0.15)"
NOT_MONITORING_COLOUR = "rgba(120, 120, 120, 0.12)"
#: Bands over a channel flagged faulty by the sensor validation (drilldiag.sensors): not an incident.
SENSOR_FAULT_COLOUR = "#E69F00"
#: The detectors the dashboard offers: the univariate one has a statistic per channel, which the review
#: and tuning plots do not draw.
DASHBOARD_DETECTORS: tuple[str, ...] = tuple(d for d in DETECTORS if d != "univariate")
#: Short names of the drawn detectors' statistics, for legends and the tuning view's choice.
GLRT_NAMES: dict[str, str] = {"t": "t-GLRT", "gaussian": "Gaussian GLRT"}
#: The isolation rules of drilldiag.vocabulary as the settings panel names them.
ISOLATION_NAMES: dict[str, str] = {"likelihood": "likelihood", "paper": "paper eq. 19"}


def statistic_column(stage: str, detector: str) -> str:
    """The Diagnosis.statistics column of a stage ("det" or "loc") and a drawn detector: g_det_t, ..."""
    suffix = DETECTION_STATISTICS[detector].removeprefix("det_")  # det_t -> t, det_gauss -> gauss
    return f"g_{stage}_{suffix}"


def heading(text: str) -> str:
    """A vocabulary label as the start of a sentence or a table cell ("Lost circulation")."""
    return text[:1].upper() + text[1:]


def event_colour(kind: str) -> str:
    return EVENT_COLOURS.get(kind, UNKNOWN_EVENT_COLOUR)


def event_name(kind: str) -> str:
    return heading(type_label(kind))
