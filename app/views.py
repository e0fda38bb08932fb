"""Small pure helpers behind the callbacks: settings from the page, zoom events, the events table,
and the schematic's state at a time. Tested without a browser.
"""

from __future__ import annotations

import re

import numpy as np
from dash import html

from app import style
from app.figures.common import SECONDS_PER_MINUTE
from app.figures.schematic import SchematicState
from app.tuning import CLUSTERED_ASSUMPTION, PER_WINDOW_ASSUMPTION, YEAR_ASSUMPTION, Readouts
from drilldiag.errors import ConfigError
from drilldiag.pipeline.results import Diagnosis, Event
from drilldiag.pipeline.settings import DiagnoserSettings

#: A relayout that carries no zoom (the graph's delayed autosize, legend clicks, selections).
NO_ZOOM = object()
_RANGE_KEY = re.compile(r"^xaxis\d*\.range\[(0|1)\]$")
_AUTORANGE_KEY = re.compile(r"^xaxis\d*\.autorange$")


def parse_settings(n_d, n_i, p_fa_d, p_fa_i, detector, isolation) -> DiagnoserSettings:
    """DiagnoserSettings from the page's fields; a wrong field raises ConfigError naming it."""

    def number(value, label: str, kind):
        try:
            parsed = kind(float(value)) if kind is int else float(value)
        except (TypeError, ValueError):
            raise ConfigError(f"{label} must be a number, got {value!r}") from None
        if kind is int and parsed != float(value):
            raise ConfigError(f"{label} must be a whole number of samples, got {value!r}")
        return parsed

    return DiagnoserSettings(
        window_detection=number(n_d, "Window N_D", int),
        window_localization=number(n_i, "Window N_I", int),
        p_fa_detection=number(p_fa_d, "P_FA,D", float),
        p_fa_localization=number(p_fa_i, "P_FA,I", float),
        detector=detector,
        isolation=isolation,
    )


def range_from_relayout(relayout: dict | None):
    """Time range in seconds from a graph's relayoutData, None for "whole log", NO_ZOOM otherwise."""
    if not relayout:
        return NO_ZOOM
    if any(_AUTORANGE_KEY.match(k) and v for k, v in relayout.items()):
        return None
    bounds = {int(m.group(1)): v for k, v in relayout.items() if (m := _RANGE_KEY.match(k))}
    for key, value in relayout.items():
        if re.match(r"^xaxis\d*\.range$", key) and isinstance(value, list | tuple) and len(value) == 2:
            bounds = {0: value[0], 1: value[1]}
    if set(bounds) != {0, 1}:
        return NO_ZOOM
    return (float(bounds[0]) * SECONDS_PER_MINUTE, float(bounds[1]) * SECONDS_PER_MINUTE)


def event_window(event: Event, log_span_s: tuple[float, float]) -> tuple[float, float]:
    """The time range that shows an event with context: its duration (at least a minute) either side."""
    pad = max(60.0, event.duration_s)
    return max(log_span_s[0], event.start_s - pad), min(log_span_s[1], event.end_s + pad)


def position_text(event: Event, segment_bounds_m) -> str:
    if event.type == "bit_plugging":
        return "at the bit"
    if not event.position:
        return "not located"
    a, b = segment_bounds_m[event.position - 1]
    return f"{event.position} ({a:g}-{b:g} m from the bit)"


def events_table(events: tuple[Event, ...], segment_bounds_m) -> html.Table | html.P:
    if not events:
        return html.P("No events: the detection statistic stayed below its threshold.", className="hint")
    header = html.Tr([html.Th(h) for h in ("", "Type", "Position", "Start", "Duration", "Magnitude")])
    rows = [
        html.Tr(
            id={"type": "event-row", "index": i},
            n_clicks=0,
            className="event-row",
            title="Show this event in every plot",
            children=[
                html.Td(html.Span(className="swatch", style={"background": style.event_colour(e.type)})),
                html.Td(style.event_name(e.type)),
                html.Td(position_text(e, segment_bounds_m)),
                html.Td(style.clock(e.start_s)),
                html.Td(f"{e.duration_s:.1f} s"),
                html.Td(style.magnitude(e.magnitude, e.magnitude_unit)),
            ],
        )
        for i, e in enumerate(events)
    ]
    return html.Table([html.Thead(header), html.Tbody(rows)], className="table")


def schematic_state(diagnosis: Diagnosis, time_s: float) -> SchematicState:
    """The isolated incident at a time: the event covering it, else the per-sample isolation, else none."""
    k = int(np.clip(np.searchsorted(diagnosis.time_s, time_s), 0, len(diagnosis.time_s) - 1))
    monitoring = bool(diagnosis.monitoring[k])
    for e in diagnosis.events:
        if e.start_s <= time_s <= e.end_s:
            return SchematicState(time_s, e.type, e.position, e.magnitude, e.magnitude_unit, monitoring)
    kind = str(diagnosis.isolated_type[k]) or None
    position = int(diagnosis.position[k]) or None
    return SchematicState(time_s, kind, position, None, "", monitoring)


def readout_table(r: Readouts) -> html.Table:
    """The tuning read-outs, one named row each (ids ro-* for tests)."""

    def fmt(value: float | None, digits: int = 3) -> str:
        return "-" if value is None or not np.isfinite(value) else f"{value:.{digits}g}"

    rows = [
        ("Threshold h", fmt(r.h, 4), "ro-h"),
        ("P_FA per sample", fmt(r.p_fa), "ro-pfa"),
        ("P_D (H1 Weibull law, eq. 25)", fmt(r.p_d), "ro-pd"),
        ("P_M = 1 − P_D", fmt(r.p_m), "ro-pm"),
        (f"Expected false alarms per hour ({PER_WINDOW_ASSUMPTION})", fmt(r.false_alarms_per_hour), "ro-fah"),
        (f"… per year ({YEAR_ASSUMPTION})", fmt(r.false_alarms_per_year), "ro-fay"),
        (
            f"Expected false alarms per hour ({CLUSTERED_ASSUMPTION})",
            fmt(r.false_alarms_per_hour_clustered)
            if r.false_alarms_per_hour_clustered is not None
            else "- (h is never exceeded under H0, so there are no clusters to count)",
            "ro-fahc",
        ),
        ("… per year, clustered", fmt(r.false_alarms_per_year_clustered), "ro-fayc"),
        (
            f"Empirical exceedance rate of h under H0 (fraction of {r.n_h0} samples)",
            fmt(r.empirical_exceedance),
            "ro-emp",
        ),
    ]
    return html.Table(
        className="table readout",
        children=[
            html.Tbody([html.Tr([html.Th(name), html.Td(value, id=id_)]) for name, value, id_ in rows])
        ],
    )
