"""The History view: filters, the false-alarm rate, the recorded events, and the CSV export."""

from __future__ import annotations

from collections.abc import Sequence

from dash import dcc, html

from drilldiag.reviews import LABELS, EventReview
from drilldiag.vocabulary import INCIDENT_TYPES, format_clock, format_magnitude

from ... import style
from ..review.labelling import LABEL_NAMES
from ..widgets import field
from .filters import UNLABELLED
from .ids import HistoryIds

#: Rows drawn in the page at most (the CSV export has them all).
MAX_ROWS = 500


def _multi(id_: str, options: list[dict]) -> dcc.Dropdown:
    return dcc.Dropdown(id=id_, options=options, multi=True, placeholder="All", className="history-filter")


def history_view() -> html.Div:
    label_options = [{"label": LABEL_NAMES[k], "value": k} for k in LABELS]
    return html.Div(
        children=[
            html.Div(
                className="row",
                children=[
                    field("Well", _multi(HistoryIds.WELL, [])),
                    field(
                        "Type",
                        _multi(
                            HistoryIds.TYPE,
                            [{"label": style.event_name(k), "value": k} for k in INCIDENT_TYPES],
                        ),
                    ),
                    field(
                        "Label",
                        _multi(
                            HistoryIds.LABEL, [*label_options, {"label": "Not reviewed", "value": UNLABELLED}]
                        ),
                    ),
                    field("Recorded between", dcc.DatePickerRange(id=HistoryIds.DATES, clearable=True)),
                    html.Button("Export CSV", id=HistoryIds.EXPORT),
                    dcc.Download(id=HistoryIds.DOWNLOAD),
                ],
            ),
            html.P(id=HistoryIds.RATE, className="lead"),
            html.P(id=HistoryIds.COUNT, className="hint"),
            html.Div(id=HistoryIds.TABLE, className="events"),
        ]
    )


def history_table(events: Sequence[EventReview]) -> html.Table | html.P:
    """The most recently recorded events first, at most :data:`MAX_ROWS`."""
    if not events:
        return html.P(
            "No recorded events match. Every diagnosis run in the dashboard is recorded here.",
            className="hint",
        )
    header = (
        "Id",
        "Log",
        "Well",
        "Recorded",
        "Type",
        "Position",
        "Start",
        "End",
        "Magnitude",
        "Label",
        "By",
        "Note",
    )
    rows = [
        html.Tr(
            [
                html.Td(e.id),
                html.Td(e.log),
                html.Td(e.well),
                html.Td(e.recorded_at.strftime("%Y-%m-%d %H:%M")),
                html.Td(
                    [
                        html.Span(className="swatch", style={"background": style.event_colour(e.type)}),
                        style.event_name(e.type),
                    ]
                ),
                html.Td("-" if e.position is None else e.position),
                html.Td(format_clock(e.start_s)),
                html.Td(format_clock(e.end_s)),
                html.Td(format_magnitude(e.magnitude, e.magnitude_unit)),
                html.Td(
                    "-" if e.label is None else LABEL_NAMES[e.label] + (" (inherited)" if e.inherited else "")
                ),
                html.Td(e.by or ""),
                html.Td(e.note),
            ]
        )
        for e in sorted(events, key=lambda e: (e.recorded_at, e.id), reverse=True)[:MAX_ROWS]
    ]
    return html.Table(
        [html.Thead(html.Tr([html.Th(h) for h in header])), html.Tbody(rows)], className="table"
    )
