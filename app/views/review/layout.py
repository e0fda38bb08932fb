"""The review view: legend strip, events table, and the statistics, parameter and measured plots."""

from __future__ import annotations

from dash import dcc, html

from drilldiag.pipeline.results import Event
from drilldiag.vocabulary import format_clock, format_magnitude

from ... import style
from ..widgets import graph, legend_strip
from .ids import ReviewIds


def review_view() -> html.Div:
    return html.Div(
        children=[
            legend_strip(),
            html.Div(
                className="row",
                children=[
                    html.H2("Events"),
                    html.Button("Show the whole log", id=ReviewIds.RESET_ZOOM),
                    html.Label(
                        [
                            html.Span("Jump to (h:mm:ss)", className="field-label"),
                            dcc.Input(
                                id=ReviewIds.JUMP_TIME,
                                type="text",
                                debounce=True,
                                placeholder="0:00:00",
                                style={"width": "7em"},
                            ),
                        ],
                        className="field jump",
                    ),
                    html.Span(id=ReviewIds.RANGE_TEXT, className="hint"),
                ],
            ),
            html.Div(id=ReviewIds.NOTICES, className="notices"),
            html.Div(id=ReviewIds.EVENTS_TABLE, className="events"),
            graph(ReviewIds.STATISTICS),
            graph(ReviewIds.PARAMETERS),
            graph(ReviewIds.MEASURED),
        ]
    )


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
            id=ReviewIds.event_row(i),
            n_clicks=0,
            className="event-row",
            title="Show this event in every plot",
            children=[
                html.Td(html.Span(className="swatch", style={"background": style.event_colour(e.type)})),
                html.Td(style.event_name(e.type)),
                html.Td(position_text(e, segment_bounds_m)),
                html.Td(format_clock(e.start_s)),
                html.Td(f"{e.duration_s:.1f} s"),
                html.Td(format_magnitude(e.magnitude, e.magnitude_unit)),
            ],
        )
        for i, e in enumerate(events)
    ]
    return html.Table([html.Thead(header), html.Tbody(rows)], className="table")


def notices_block(diagnosis, well_text: str) -> list[html.P]:
    """The well a diagnosis used, then its notices and its warnings (the core's own words), each a line:
    a result is never shown without what qualifies it."""
    # Read by name: the Diagnosis carries them once the core's fit check and no-event explanations land.
    warnings = tuple(getattr(diagnosis, "warnings", ()) or ())
    notices = tuple(getattr(diagnosis, "notices", ()) or ())
    lines = [html.P(well_text, className="hint")]
    lines += [html.P(w, className="message warning") for w in warnings]
    lines += [
        html.P(n, className="message warning" if n.lower().startswith("warning") else "message")
        for n in notices
    ]
    return lines
