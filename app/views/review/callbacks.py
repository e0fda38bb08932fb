"""The review view's callbacks: a new run fills the events table (and sets the other views' starting
points), zoom and event rows move every plot, and the plots are built, or patched on zoom."""

from __future__ import annotations

import json
import math

from dash import Dash, Input, Output, Patch, State, ctx, no_update

from drilldiag.vocabulary import format_clock

from ... import style
from ...engine import Engine
from ...figures import review
from ...figures.common import (
    SECONDS_PER_MINUTE,
    cursor_shape,
    downsampled_series,
    recording_series,
    typed_array,
)
from ..feedback import only_triggered_by
from ..ids import PageIds
from ..schematic.ids import SchematicIds
from ..settings.ids import SettingsIds
from ..tuning.ids import TuningIds
from . import labelling
from .ids import ReviewIds
from .layout import events_table, notices_block
from .navigation import NO_ZOOM, event_window, parse_clock, range_from_relayout, time_window


def _series_patch(recorded: list, x_range_s) -> Patch:
    """Only the re-downsampled lines (from their index among the figure's traces and full-resolution
    series, recorded when the figure was built) and the x range: shapes and styling stay in the browser,
    and no figure is built."""
    patch = Patch()
    for i, series in recorded:
        x, y = downsampled_series(series, x_range_s)
        patch["data"][i]["x"] = typed_array(x)
        patch["data"][i]["y"] = typed_array(y)
    _range_patch(patch, x_range_s)
    return patch


def _range_patch(patch: Patch, x_range_s) -> None:
    # Plotly writes autorange=True back into the layout after the first draw; a range alone is ignored.
    patch["layout"]["xaxis"]["autorange"] = x_range_s is None
    if x_range_s is not None:
        patch["layout"]["xaxis"]["range"] = [x / SECONDS_PER_MINUTE for x in x_range_s]


def _cursor_patch(patch: Patch, time_s: float) -> Patch:
    patch["layout"]["shapes"][0] = cursor_shape(float(time_s))
    return patch


def _full_figures(engine: Engine, key: str, x_range_s) -> tuple[dict, dict]:
    """The three review figures of a run for a range (None: the whole log), and the full-resolution
    series of their lines by graph, for :func:`_series_patch`."""
    result = engine.result(key)
    log, d, band = engine.run_log(key), result.diagnosis, result.h0_band
    incidents = engine.truth_incidents(result.log_id)
    with recording_series() as series:
        figures = {
            ReviewIds.MEASURED: review.measured_figure(log, d, x_range_s, incidents=incidents),
            ReviewIds.PARAMETERS: review.parameters_figure(log, d, band, x_range_s, incidents=incidents),
            ReviewIds.STATISTICS: review.statistics_figure(d, x_range_s, incidents=incidents),
        }
    recorded = {
        g: [(i, series[t.uid]) for i, t in enumerate(f.data) if t.uid in series] for g, f in figures.items()
    }
    return figures, recorded


def first_view(engine: Engine, key: str) -> dict:
    """The review of a whole run as the page first draws it: {graph: figure JSON} and the range text.

    Made once per run and kept beside it (:meth:`Engine.derived`), by the background job that diagnosed
    it while the diagnosis is still in its memory: the server then draws a day's review without first
    loading the day's diagnosis (144 MB, seconds) and building its figures."""

    def make() -> dict:
        d = engine.result(key).diagnosis
        figures, _ = _full_figures(engine, key, None)
        for f in figures.values():
            f.update_layout(uirevision=key)
        return {
            "figures": {g: f.to_json() for g, f in figures.items()},
            "range_text": _range_text((float(d.time_s[0]), float(d.time_s[-1]))),
        }

    return engine.derived("review-view", key, make)


def _whole(engine: Engine, key: str) -> tuple[float, float]:
    t = engine.result(key).diagnosis.time_s
    return float(t[0]), float(t[-1])


def _range_text(shown: tuple[float, float]) -> str:
    return f"Showing {format_clock(shown[0])} to {format_clock(shown[1])} (h:mm:ss)."


def register(app: Dash, engine: Engine) -> None:
    labelling.register(app, engine)

    @app.callback(
        output={
            "table": Output(ReviewIds.EVENTS_TABLE, "children"),
            "notices": Output(ReviewIds.NOTICES, "children"),
            "time_min": Output(SchematicIds.TIME_SLIDER, "min"),
            "time_max": Output(SchematicIds.TIME_SLIDER, "max"),
            "time_marks": Output(SchematicIds.TIME_SLIDER, "marks"),
            "time": Output(SchematicIds.TIME_SLIDER, "value"),
            "h1_start": Output(TuningIds.H1_START, "value"),
            "h1_end": Output(TuningIds.H1_END, "value"),
            "log_p_fa": Output(TuningIds.P_FA_SLIDER, "value"),
        },
        inputs={"run_data": Input(PageIds.RUN, "data")},
    )
    def new_run(run_data):
        """The events table of a new run; the schematic's time range starts at its first event, which is
        also the tuning view's first H1 interval, and the P_FA slider starts at the run's P_FA,D."""
        if not run_data:
            return {
                "table": [],
                "notices": [],
                "time_min": 0,
                "time_max": 1,
                "time_marks": {},
                "time": 0,
                "h1_start": None,
                "h1_end": None,
                "log_p_fa": no_update,
            }
        result = engine.result(run_data["key"])
        d = result.diagnosis
        t0, t1 = float(d.time_s[0]), float(d.time_s[-1])
        first = d.events[0] if d.events else None
        reviews = engine.event_reviews(run_data["key"])
        return {
            "table": events_table(d.events, engine.run_well(run_data["key"]).segment_bounds_m, reviews),
            "notices": notices_block(d, engine.describe_well(result.well_id, result.log_id)),
            "time_min": t0,
            "time_max": t1,
            "time_marks": {
                round(e.start_s): {"label": "▲", "style": {"color": style.event_colour(e.type)}}
                for e in d.events
            },
            "time": first.start_s if first else t0,
            "h1_start": first.start_s if first else None,
            "h1_end": first.end_s if first else None,
            "log_p_fa": math.log10(result.settings.p_fa_detection),
        }

    @app.callback(
        Output(PageIds.X_RANGE, "data"),
        inputs={
            "relayouts": {g: Input(g, "relayoutData") for g in ReviewIds.GRAPHS},
            "reset": Input(ReviewIds.RESET_ZOOM, "n_clicks"),
            "jump": Input(ReviewIds.JUMP_TIME, "value"),
            "run_data": Input(PageIds.RUN, "data"),
        },
        prevent_initial_call=True,
    )
    def navigate(relayouts, reset, jump, run_data):
        """Zoom on any review plot, a time typed in or the reset button sets the range all plots show (an
        event row: :func:`select_event`)."""
        trigger = ctx.triggered_id
        if trigger in (PageIds.RUN, ReviewIds.RESET_ZOOM):
            return None
        if trigger == ReviewIds.JUMP_TIME:
            jump_s = parse_clock(jump)
            if jump_s is None or not run_data:
                return no_update
            d = engine.result(run_data["key"]).diagnosis
            return list(time_window(jump_s, (float(d.time_s[0]), float(d.time_s[-1]))))
        if trigger not in relayouts:  # the table was emptied, or several inputs at once (a failed run)
            return no_update
        x_range = range_from_relayout(relayouts[trigger])
        return no_update if x_range is NO_ZOOM else (None if x_range is None else list(x_range))

    @app.callback(
        output={
            "time": Output(SchematicIds.TIME_SLIDER, "value", allow_duplicate=True),
            "h1_start": Output(TuningIds.H1_START, "value", allow_duplicate=True),
            "h1_end": Output(TuningIds.H1_END, "value", allow_duplicate=True),
            "row_classes": Output(ReviewIds.EVENT_ROW_ALL, "className"),
            "x_range": Output(PageIds.X_RANGE, "data", allow_duplicate=True),
            "row_cursor": Output(PageIds.ROW_CURSOR, "data"),
        },
        inputs={"clicks": Input(ReviewIds.EVENT_ROW_ALL, "n_clicks")},
        state={"run_data": State(PageIds.RUN, "data")},
        prevent_initial_call=True,
    )
    def select_event(clicks, run_data):
        """An event row shows the event in every plot, moves the schematic's time (the plots' cursor) to
        its middle and makes it the tuning view's H1. Range and time in one answer: the review plots
        draw both in one patch, and the schematic, told by ``row_cursor``, sends no cursor of its own."""
        trigger = ctx.triggered_id
        if not isinstance(trigger, dict) or not ctx.triggered[0]["value"] or not run_data:
            return {
                "time": no_update,
                "h1_start": no_update,
                "h1_end": no_update,
                "row_classes": [no_update] * len(clicks),
                "x_range": no_update,
                "row_cursor": no_update,
            }
        d = engine.result(run_data["key"]).diagnosis
        e = d.events[trigger["index"]]
        middle = e.start_s + e.duration_s / 2
        return {
            "x_range": list(event_window(e, (float(d.time_s[0]), float(d.time_s[-1])))),
            "row_cursor": middle,
            "time": middle,
            "h1_start": e.start_s,
            "h1_end": e.end_s,
            "row_classes": [
                "event-row selected" if i == trigger["index"] else "event-row" for i in range(len(clicks))
            ],
        }

    @app.callback(
        output={
            "figures": {g: Output(g, "figure") for g in ReviewIds.GRAPHS},
            "range_text": Output(ReviewIds.RANGE_TEXT, "children"),
            "drawn": Output(PageIds.DRAWN, "data"),
        },
        inputs={"run_data": Input(PageIds.RUN, "data"), "x_range": Input(PageIds.X_RANGE, "data")},
        state={
            "status": State(SettingsIds.RUN_STATUS, "children"),
            "log_id": State(SettingsIds.LOG, "value"),
            "time_s": State(SchematicIds.TIME_SLIDER, "value"),
        },
    )
    def review_figures(run_data, x_range, status, log_id, time_s):
        """Full figures for a new run (with the run key as "drawn"); re-downsampled data and the cursor at
        the schematic's time on zoom (an event row sets range and time in one answer: one patch, one
        redraw of each plot). Without a run, or after a failed one, the plots are cleared: never a
        previous log's plots under this one. The time is a State, not an Input: as an Input, a new run's
        first draw would wait for the events table, which sets it."""
        if not run_data:
            failed = bool(log_id and isinstance(status, str) and status)
            text = (
                f"The diagnosis of {log_id} failed: {status}"
                if failed
                else "Run a diagnosis to see its review."
            )
            empty = review.review_figure_empty("Diagnosis failed: nothing to show" if failed else "")
            return {"figures": {g: empty for g in ReviewIds.GRAPHS}, "range_text": text, "drawn": None}
        key = run_data["key"]
        rng = tuple(x_range) if x_range else None
        zoom = only_triggered_by(f"{PageIds.X_RANGE}.data")
        if rng is None and not zoom:  # a new run, or the whole log again: the view made with the run
            view = first_view(engine, key)
            figures = {g: json.loads(f) for g, f in view["figures"].items()}
            return {"figures": figures, "range_text": view["range_text"], "drawn": key}
        text = _range_text(rng or _whole(engine, key))
        if zoom:  # re-downsample the lines only (their series recorded once per process)
            recorded = engine.kept(f"series:{key}")
            if recorded is None:
                recorded = _full_figures(engine, key, rng)[1]
                engine.keep(f"series:{key}", recorded)
            patches = {g: _series_patch(recorded[g], rng) for g in ReviewIds.GRAPHS}
            if time_s is not None:
                patches = {g: _cursor_patch(p, time_s) for g, p in patches.items()}
            return {"figures": patches, "range_text": text, "drawn": no_update}
        figures, _ = _full_figures(engine, key, rng)
        for f in figures.values():
            f.update_layout(uirevision=key)
        return {"figures": figures, "range_text": text, "drawn": key}

    @app.callback(
        Output(SchematicIds.TIME_SLIDER, "value", allow_duplicate=True),
        inputs={"clicks": {g: Input(g, "clickData") for g in ReviewIds.GRAPHS}},
        prevent_initial_call=True,
    )
    def click_time(clicks):
        """A click in any review plot sets the schematic's time (and so the plots' cursor)."""
        click = clicks[ctx.triggered_id]
        if not click or not click.get("points"):
            return no_update
        return float(click["points"][0]["x"]) * SECONDS_PER_MINUTE
