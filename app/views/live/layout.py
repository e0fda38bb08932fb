"""The Live view: source and speed, start / stop / acknowledge, the alarm banner, the rig state and the
rolling figure; ``banner_view`` and ``status_text`` are pure functions of a board."""

from __future__ import annotations

from dash import dcc, html

from drilldiag.pipeline import rigstate
from drilldiag.vocabulary import format_clock, format_magnitude

from ... import style
from ..review.layout import position_text
from ..widgets import field, graph
from .board import Banner, LiveBoard
from .ids import LiveIds

#: Replay speeds offered: log seconds per wall-clock second.
SPEEDS = (1, 5, 10, 20, 50)
TICK_MS = 1000
#: The rig states of drilldiag.pipeline.rigstate, in an operator's words.
RIG_STATE_WORDS = {
    rigstate.CIRCULATING: "circulating, detection on",
    rigstate.PUMP_RAMP: "pump rate changing, detection off",
    rigstate.SETTLING: "settling after a pump-rate change, detection off",
    rigstate.RE_REFERENCING: "re-referencing at the new operating point, detection off",
    rigstate.PUMPS_OFF: "pumps off, detection off",
}


def live_view(choices: list[dict]) -> html.Div:
    """``choices``: the dropdown's options (value: a log id) of the logs that can be replayed."""
    return html.Div(
        className="live",
        children=[
            html.Div(
                className="row",
                children=[
                    field(
                        "Log",
                        dcc.Dropdown(
                            id=LiveIds.SOURCE,
                            options=choices,
                            value=choices[0]["value"] if choices else None,
                            clearable=False,
                            style={"minWidth": "22rem"},
                        ),
                    ),
                    field(
                        "Speed",
                        dcc.RadioItems(
                            id=LiveIds.SPEED,
                            options=[{"label": f"{s}×", "value": s} for s in SPEEDS],
                            value=SPEEDS[-1],
                            inline=True,
                        ),
                    ),
                    html.Button("Start", id=LiveIds.START),
                    html.Button("Stop", id=LiveIds.STOP),
                    html.Button("Acknowledge", id=LiveIds.ACKNOWLEDGE),
                ],
            ),
            dcc.Loading(html.Div(id=LiveIds.STATUS, className="hint"), type="dot"),
            html.Div(id=LiveIds.BANNER, className="live-banner live-banner-none"),
            html.Div(id=LiveIds.RIG_STATE, className="live-rig-state"),
            graph(LiveIds.FIGURE),
            dcc.Interval(id=LiveIds.TICK, interval=TICK_MS, disabled=True),
            dcc.Store(id=LiveIds.SESSION),
        ],
    )


def banner_view(banner: Banner | None, now_s: float | None, segment_bounds_m) -> tuple[list, str]:
    """(children, class name) of the alarm banner: type, position, magnitude, since when."""
    if banner is None:
        return [html.Span("No alarm")], "live-banner live-banner-none"
    e = banner.event
    since = f"since {format_clock(e.start_s)}"
    if now_s is not None and banner.open:
        since += f" ({now_s - e.start_s:.0f} s)"
    if not banner.open:
        since += f", ended {format_clock(e.end_s)}"
    state = "Acknowledged" if banner.acknowledged else ("ALARM" if banner.open else "Alarm (ended)")
    children = [
        html.Strong(state, className="live-banner-state"),
        html.Span(className="swatch", style={"background": style.event_colour(e.type)}),
        html.Strong(style.event_name(e.type)),
        html.Span(f"position {position_text(e, segment_bounds_m)}"),
        html.Span(format_magnitude(e.magnitude, e.magnitude_unit)),
        html.Span(since),
    ]
    kind = "acknowledged" if banner.acknowledged else ("alarm" if banner.open else "ended")
    return children, f"live-banner live-banner-{kind}"


def status_text(board: LiveBoard, speed: int, done: bool) -> str:
    if board.time_s is None:
        return f"{board.label}: calibrated, starting"
    where = "replayed to the end" if done else f"at {speed}×"
    events = len(board.events)
    return (
        f"{board.label}: {format_clock(board.time_s)} of log time, {board.rows} rows diagnosed, {where}; "
        f"{events} event{'s' if events != 1 else ''} so far"
    )


def rig_state_text(state: str | None) -> str:
    if state is None:
        return ""
    return f"Rig state: {RIG_STATE_WORDS.get(state, state)}"


#: A source value that follows a library log as it grows instead of replaying it.
FOLLOW_PREFIX = "follow:"


def live_choices(engine, run_data: dict | None) -> list[dict]:
    """The source dropdown's options: the bundled cases and the library's logs replayed, each library CSV
    log also followed as it is written (value ``FOLLOW_PREFIX + log id``), and the page's own upload."""
    options = [{"label": case.title, "value": case.name} for case in engine.cases()]
    for case in engine.library_cases():
        options.append({"label": f"{case.title} (replay)", "value": case.name})
        if case.file.lower().endswith(".csv"):
            options.append(
                {"label": f"{case.title} (follow as it is written)", "value": FOLLOW_PREFIX + case.name}
            )
    log_id = (run_data or {}).get("log")
    if log_id and log_id not in {o["value"] for o in options}:
        options.append({"label": engine.label(log_id), "value": log_id})
    return options
