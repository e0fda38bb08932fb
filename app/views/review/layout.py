"""The review view: legend strip, events table, and the statistics, parameter and measured plots."""

from __future__ import annotations

from collections.abc import Sequence

from dash import dcc, html

from drilldiag.pipeline.results import Event
from drilldiag.reviews import EventReview
from drilldiag.vocabulary import format_clock, format_magnitude

from ... import style
from ..widgets import graph, legend_strip
from .download import download_controls
from .ids import ReviewIds
from .labelling import review_cells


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
                    download_controls(),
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
    text = f"{event.position} ({a:g}-{b:g} m from the bit)"
    if event.position_margin_nats is not None:  # the position's confidence (docs/method.md)
        text += f", {event.position_margin_nats:.1f} nats ahead of the next"
    return text


def alternatives_text(event: Event) -> str:
    """The other types the sensor layout could not exclude, most likely first ("" for none)."""
    return ", ".join(style.event_name(t) for t in event.alternatives)


def events_table(
    events: tuple[Event, ...], segment_bounds_m, reviews: Sequence[EventReview | None] = ()
) -> html.Table | html.P:
    """The events with their recorded reviews (``reviews[i]`` of ``events[i]``; none: not recorded)."""
    if not events:
        return html.P("No events.", className="hint")
    reviews = list(reviews) or [None] * len(events)
    # A reduced sensor layout may leave types it cannot exclude: a column only when some event has them.
    alternatives = any(e.alternatives for e in events)
    titles = ("", "Type", "Position", "Start", "Duration", "Magnitude", *(("Or",) if alternatives else ()))
    header = html.Tr([html.Th(h) for h in (*titles, "Label", "Note")])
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
                *((html.Td(alternatives_text(e)),) if alternatives else ()),
                *review_cells(i, reviews[i]),
            ],
        )
        for i, e in enumerate(events)
    ]
    return html.Table([html.Thead(header), html.Tbody(rows)], className="table")


def notices_block(diagnosis, well_text: str) -> list[html.P]:
    """The well a diagnosis used, then its warnings (a well file that does not fit the log, an H0
    interval that is not one steady condition) and its notes (monitoring off, exceedances in no event),
    each a line in the core's own words: a result is never shown without what qualifies it."""
    lines = [html.P(well_text, className="hint")]
    lines += [html.P(f"Warning: {w}", className="message warning") for w in diagnosis.warnings]
    lines += [html.P(n[:1].upper() + n[1:] + ".", className="hint") for n in diagnosis.notes]
    return lines
