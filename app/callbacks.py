"""Callbacks, registered on the app passed in (never the global registry: see docs/dashboard.md).

Callbacks that take user input show a DrilldiagError in its own words and anything else as a one-line
internal error (traceback to the server log), never a traceback in the page.
"""

from __future__ import annotations

import base64
import binascii
import logging
import math

import numpy as np
from dash import ALL, Dash, Input, Output, Patch, State, ctx, no_update

from app import style
from app.engine import UPLOAD_PREFIX, Engine
from app.figures import review
from app.figures import tuning as tuning_figures
from app.figures.common import SECONDS_PER_MINUTE, cursor_shape
from app.figures.schematic import SchematicState, schematic_figure
from app.layout import PFA_SLIDER_MIN, UPLOAD_LIMIT_BYTES, UPLOAD_LIMIT_MB
from app.tuning import STATISTICS, fitted_line, probability_points, readouts, samples_in
from app.urlstate import ViewState, parse_query
from app.views import (
    NO_ZOOM,
    event_window,
    events_table,
    parse_settings,
    range_from_relayout,
    readout_table,
    schematic_state,
)
from drilldiag.errors import DrilldiagError, LogError

SETTINGS_OUTPUTS = ("n-d", "n-i", "pfa-d", "pfa-i", "detector", "isolation")
SETTINGS_FIELDS = (
    "window_detection",
    "window_localization",
    "p_fa_detection",
    "p_fa_localization",
    "detector",
    "isolation",
)
REVIEW_GRAPHS = ("fig-measured", "fig-params", "fig-stats")
BACKGROUND_POLL_MS = 250
SELECT_LOG_OUTPUTS = 8 + len(SETTINGS_OUTPUTS)
logger = logging.getLogger(__name__)


def _message(text: str, kind: str = "error") -> dict:
    return {"children": text, "className": f"message {kind}"}


def plain_error(exc: Exception) -> str:
    """A user's problem (DrilldiagError) in its own words; anything else as a one-line internal error,
    with the traceback in the server log and never in the page."""
    if isinstance(exc, DrilldiagError):
        return str(exc)
    logger.error("dashboard: unexpected error", exc_info=exc)
    return f"Internal error ({type(exc).__name__}: {exc}). The details are in the server log."


def decode_upload(contents: str, filename: str) -> bytes:
    """Bytes of a dcc.Upload data URL, with the size limit enforced here too (the browser's is silent)."""
    try:
        data = base64.b64decode(contents.split(",", 1)[1], validate=True)
    except (IndexError, ValueError, binascii.Error):
        raise LogError(f"{filename}: the upload arrived damaged; try again") from None
    if len(data) > UPLOAD_LIMIT_BYTES:
        raise LogError(
            f"{filename} is {len(data) / 1048576:.1f} MB; the upload limit is {UPLOAD_LIMIT_MB} MB "
            "(put bigger logs in the server's sample folder)"
        )
    return data


def only_triggered_by(*props: str) -> bool:
    """True when every changed input is one of props: a Patch is safe only when the figure already
    exists, i.e. not when a new run (which rebuilds the figure) fired at the same time."""
    changed = set(ctx.triggered_prop_ids)
    return bool(changed) and changed <= set(props)


def _data_patch(fig, x_range_s) -> Patch:
    """Only the re-downsampled trace data and the x range: shapes and styling stay in the browser."""
    patch = Patch()
    for i, trace in enumerate(fig.data):
        patch["data"][i]["x"] = trace.x
        patch["data"][i]["y"] = trace.y
    # Plotly writes autorange=True back into the layout after the first draw; a range alone is ignored.
    patch["layout"]["xaxis"]["autorange"] = x_range_s is None
    if x_range_s is not None:
        patch["layout"]["xaxis"]["range"] = [x / SECONDS_PER_MINUTE for x in x_range_s]
    return patch


def register_callbacks(app: Dash, engine: Engine, background_manager) -> None:
    settings_outputs = [Output(i, "value", allow_duplicate=True) for i in SETTINGS_OUTPUTS]

    @app.callback(
        Output("log", "value"),
        Output("log", "options"),
        Output("cal-start", "value"),
        Output("cal-end", "value"),
        *settings_outputs,
        Output("data-message", "children"),
        Output("data-message", "className"),
        Output("upload", "contents"),
        Output("tabs", "value"),
        Input("url", "search"),
        Input({"type": "open-case", "name": ALL}, "n_clicks"),
        Input("upload", "contents"),
        Input("log", "value"),
        State("upload", "filename"),
        State("log", "options"),
        prevent_initial_call="initial_duplicate",
    )
    def select_log(search, _opened, contents, chosen, filename, options):
        """The log on show: from the link, a landing card, an upload or the dropdown."""
        bundled = [{"label": c.title, "value": c.name} for c in engine.cases()]
        uploaded = [o for o in (options or []) if str(o["value"]).startswith(UPLOAD_PREFIX)]
        settings = [no_update] * len(SETTINGS_OUTPUTS)
        trigger = ctx.triggered_id
        cal, tab, log_id, message = (None, None), no_update, chosen, _message("", "")
        try:
            if trigger == "upload":
                if not contents:
                    return (no_update,) * SELECT_LOG_OUTPUTS
                log_id, log = engine.add_upload(filename, decode_upload(contents, filename))
                uploaded = [o for o in uploaded if o["value"] != log_id]
                uploaded.append({"label": engine.label(log_id), "value": log_id})
                message = _message(" ".join(("Loaded.", *log.notices)), "ok")
                tab = "review"
            elif isinstance(trigger, dict):
                if not any(_opened):
                    return (no_update,) * SELECT_LOG_OUTPUTS
                log_id, tab = trigger["name"], "review"
            elif trigger == "url" or trigger is None:
                view = parse_query(search)
                log_id = view.log
                if view.settings:
                    settings = [view.settings.get(f, no_update) for f in SETTINGS_FIELDS]
                    settings[2:4] = [f"{v:g}" if isinstance(v, float) else v for v in settings[2:4]]
                if log_id:
                    cal, tab = view.calibration_s or (None, None), "review"
            if log_id and cal == (None, None):
                cal = engine.default_interval(log_id)
            if log_id and trigger in ("log", "url", None):
                notices = engine.log(log_id).notices
                message = _message(" ".join(notices), "ok") if notices else message
        except Exception as exc:  # the page says what went wrong; the server log keeps the traceback
            error = _message(plain_error(exc))
            return (
                no_update,
                bundled + uploaded,
                no_update,
                no_update,
                *settings,
                error["children"],
                error["className"],
                None,
                no_update,
            )
        # Without a log nothing else changes, so no diagnosis is started for an empty page.
        unchanged = not log_id
        return (
            no_update if unchanged else log_id,
            bundled + uploaded,
            no_update if unchanged else cal[0],
            no_update if unchanged else cal[1],
            *settings,
            message["children"],
            message["className"],
            None if trigger == "upload" else no_update,
            tab,
        )

    @app.callback(
        Output("query", "data"),
        Input("log", "value"),
        Input("cal-start", "value"),
        Input("cal-end", "value"),
        *(Input(i, "value") for i in SETTINGS_OUTPUTS),
    )
    def query(log_id, start, end, *values):
        cal = (float(start), float(end)) if start is not None and end is not None else None
        return ViewState(log_id, cal, dict(zip(SETTINGS_FIELDS, values, strict=True))).to_query()

    # replaceState changes the address bar without a popstate, so the Location never loops back.
    app.clientside_callback(
        "function(q) { if (q !== null && q !== undefined && window.location.search !== q) {"
        " window.history.replaceState(null, '', window.location.pathname + q); } return q; }",
        Output("query", "modified_timestamp"),
        Input("query", "data"),
    )

    @app.callback(
        Output("overview", "figure"),
        Input("log", "value"),
        Input("cal-start", "value"),
        Input("cal-end", "value"),
    )
    def overview(log_id, start, end):
        if not log_id:
            return review.overview_figure_empty()
        try:
            log = engine.log(log_id)
        except DrilldiagError:
            return review.overview_figure_empty()
        cal = (float(start), float(end)) if start is not None and end is not None else None
        return review.overview_figure(log, cal)

    @app.callback(
        Output("cal-start", "value", allow_duplicate=True),
        Output("cal-end", "value", allow_duplicate=True),
        Input("overview", "selectedData"),
        prevent_initial_call=True,
    )
    def drag_interval(selected):
        x = ((selected or {}).get("range") or {}).get("x")
        if not x:
            return no_update, no_update
        return round(min(x) * SECONDS_PER_MINUTE, 1), round(max(x) * SECONDS_PER_MINUTE, 1)

    @app.callback(
        Output("run", "data"),
        Output("run-status", "children"),
        Output("run-status", "className"),
        Input("run-button", "n_clicks"),
        Input("log", "value"),
        Input("cal-start", "value"),
        Input("cal-end", "value"),
        *(Input(i, "value") for i in SETTINGS_OUTPUTS),
        background=True,
        manager=background_manager,
        running=[
            (Output("run-button", "disabled"), True, False),
            (Output("cancel-button", "disabled"), False, True),
        ],
        progress=[Output("run-progress", "children")],
        cancel=[Input("cancel-button", "n_clicks")],
        interval=BACKGROUND_POLL_MS,
        prevent_initial_call=True,
    )
    def run(set_progress, _clicked, log_id, start, end, *values):
        """Diagnose off the request thread; the result stays on the server, its key goes to the browser."""
        if not log_id or start is None or end is None:
            return no_update, "", "message"
        try:
            settings = parse_settings(*values)
            key = engine.run(
                log_id, (float(start), float(end)), settings, progress=lambda s: set_progress((s,))
            )
        except Exception as exc:  # the page says what went wrong; the server log keeps the traceback
            set_progress(("",))
            return None, plain_error(exc), "message error"
        set_progress(("",))
        n = len(engine.result(key).diagnosis.events)
        return ({"key": key, "log": log_id}, f"Diagnosis ready: {n} event{'s' * (n != 1)}.", "message ok")

    @app.callback(
        Output("events-table", "children"),
        Output("time-slider", "min"),
        Output("time-slider", "max"),
        Output("time-slider", "marks"),
        Output("time-slider", "value"),
        Output("h1-start", "value"),
        Output("h1-end", "value"),
        Output("pfa-slider", "value"),
        Input("run", "data"),
    )
    def new_run(run_data):
        if not run_data:
            return [], 0, 1, {}, 0, None, None, no_update
        result = engine.result(run_data["key"])
        d = result.diagnosis
        t0, t1 = float(d.time_s[0]), float(d.time_s[-1])
        marks = {
            round(e.start_s): {"label": "▲", "style": {"color": style.event_colour(e.type)}} for e in d.events
        }
        first = d.events[0] if d.events else None
        return (
            events_table(d.events, engine.well.segment_bounds_m),
            t0,
            t1,
            marks,
            first.start_s if first else t0,
            first.start_s if first else None,
            first.end_s if first else None,
            math.log10(result.settings.p_fa_detection),
        )

    @app.callback(
        Output("x-range", "data"),
        *(Input(g, "relayoutData") for g in REVIEW_GRAPHS),
        Input({"type": "event-row", "index": ALL}, "n_clicks"),
        Input("reset-zoom", "n_clicks"),
        Input("run", "data"),
        prevent_initial_call=True,
    )
    def navigate(*args):
        """Zoom on any review plot, an event row or the reset button sets the range all plots show."""
        trigger = ctx.triggered_id
        run_data = args[-1]
        if trigger in ("run", "reset-zoom"):
            return None
        if isinstance(trigger, dict):
            if not ctx.triggered[0]["value"] or not run_data:
                return no_update
            d = engine.result(run_data["key"]).diagnosis
            return list(event_window(d.events[trigger["index"]], (float(d.time_s[0]), float(d.time_s[-1]))))
        x_range = range_from_relayout(args[REVIEW_GRAPHS.index(trigger)])
        return no_update if x_range is NO_ZOOM else (None if x_range is None else list(x_range))

    @app.callback(
        Output("time-slider", "value", allow_duplicate=True),
        Output("h1-start", "value", allow_duplicate=True),
        Output("h1-end", "value", allow_duplicate=True),
        Output({"type": "event-row", "index": ALL}, "className"),
        Input({"type": "event-row", "index": ALL}, "n_clicks"),
        State("run", "data"),
        prevent_initial_call=True,
    )
    def select_event(clicks, run_data):
        """An event row also moves the schematic's time and makes the event the tuning view's H1."""
        trigger = ctx.triggered_id
        if not isinstance(trigger, dict) or not ctx.triggered[0]["value"] or not run_data:
            return no_update, no_update, no_update, [no_update] * len(clicks)
        e = engine.result(run_data["key"]).diagnosis.events[trigger["index"]]
        classes = ["event-row selected" if i == trigger["index"] else "event-row" for i in range(len(clicks))]
        return (e.start_s + e.duration_s / 2, e.start_s, e.end_s, classes)

    @app.callback(
        *(Output(g, "figure") for g in REVIEW_GRAPHS),
        Output("review-range", "children"),
        Output("drawn", "data"),
        Input("run", "data"),
        Input("x-range", "data"),
    )
    def review_figures(run_data, x_range):
        """Full figures for a new run (with the run key as "drawn"); re-downsampled data on zoom."""
        if not run_data:
            return no_update, no_update, no_update, "Run a diagnosis to see its review.", None
        result = engine.result(run_data["key"])
        log = engine.log(result.log_id)
        rng = tuple(x_range) if x_range else None
        figs = [
            review.measured_figure(log, result.diagnosis, rng),
            review.parameters_figure(log, result.diagnosis, result.band, rng),
            review.statistics_figure(result.diagnosis, rng),
        ]
        shown = rng or (float(log.time_s[0]), float(log.time_s[-1]))
        text = f"Showing {style.clock(shown[0])} to {style.clock(shown[1])} (hh:mm:ss)."
        if only_triggered_by("x-range.data"):
            return (*(_data_patch(f, rng) for f in figs), text, no_update)
        for f in figs:
            f.update_layout(uirevision=run_data["key"])
        return (*figs, text, run_data["key"])

    @app.callback(
        Output("time-slider", "value", allow_duplicate=True),
        *(Input(g, "clickData") for g in REVIEW_GRAPHS),
        prevent_initial_call=True,
    )
    def click_time(*clicks):
        click = clicks[REVIEW_GRAPHS.index(ctx.triggered_id)]
        if not click or not click.get("points"):
            return no_update
        return float(click["points"][0]["x"]) * SECONDS_PER_MINUTE

    @app.callback(
        Output("fig-schematic", "figure"),
        Output("schematic-time", "children"),
        *(Output(g, "figure", allow_duplicate=True) for g in REVIEW_GRAPHS),
        Input("time-slider", "value"),
        Input("run", "data"),
        Input("tabs", "value"),
        State("drawn", "data"),
        prevent_initial_call="initial_duplicate",
    )
    def schematic(time_s, run_data, tab, drawn):
        """The schematic at the slider's time (drawn only while its tab is open, so it never competes with
        the review plots); the same time is the cursor line in the review plots."""
        if not run_data:
            return (
                schematic_figure(engine.well, SchematicState(0.0)),
                "Normal state shown: no diagnosis yet.",
                no_update,
                no_update,
                no_update,
            )
        d = engine.result(run_data["key"]).diagnosis
        state = schematic_state(d, float(time_s))
        cursor = Patch()
        cursor["layout"]["shapes"][0] = cursor_shape(float(time_s))
        drawn_now = drawn == run_data["key"] and only_triggered_by("time-slider.value")
        cursors = (cursor,) * 3 if drawn_now else (no_update,) * 3
        return (
            schematic_figure(engine.well, state) if tab == "schematic" else no_update,
            f"Time {style.clock(float(time_s))} "
            f"({float(time_s) / SECONDS_PER_MINUTE:.2f} min): {state.headline()}",
            *cursors,
        )

    @app.callback(
        Output("fig-weibull", "figure"),
        Output("fig-tune-g", "figure"),
        Output("readouts", "children"),
        Output("pfa-slider", "value", allow_duplicate=True),
        Output("pd-slider", "value"),
        Input("run", "data"),
        Input("tune-stat", "value"),
        Input("h1-start", "value"),
        Input("h1-end", "value"),
        Input("pfa-slider", "value"),
        Input("pd-slider", "value"),
        Input("tabs", "value"),
        prevent_initial_call="initial_duplicate",
    )
    def tune(run_data, column, h1_start, h1_end, log_p_fa, p_d, tab):
        """Weibull fits under H0 and H1, built when the tuning tab opens; a slider move only patches the
        threshold lines and read-outs."""
        if not run_data:
            return no_update, no_update, "Run a diagnosis to tune its thresholds.", no_update, no_update
        if tab != "tuning":
            return (no_update,) * 5
        result = engine.result(run_data["key"])
        d = result.diagnosis
        label, window_field = STATISTICS[column]
        h1 = (float(h1_start), float(h1_end)) if h1_start is not None and h1_end is not None else None
        g = d.statistics[column].to_numpy(float) if column in d.statistics else np.full(len(d.time_s), np.nan)
        fits = engine.weibull_fits(run_data["key"], column, h1)
        g_h0, g_h1 = samples_in(d.time_s, g, result.interval_s), samples_in(d.time_s, g, h1)
        if fits.h0 is None:
            return (
                no_update,
                no_update,
                "Too few H0 samples of this statistic to fit a Weibull law.",
                no_update,
                no_update,
            )
        try:
            by_pd = only_triggered_by("pd-slider.value") and fits.h1 is not None
            r = readouts(
                engine.core,
                fits.h0,
                fits.h1,
                g_h0,
                g_h1.size,
                1.0 / float(np.median(np.diff(d.time_s))),
                getattr(result.settings, window_field),
                **({"p_d": p_d} if by_pd else {"p_fa": 10.0**log_p_fa}),
            )
        except DrilldiagError as exc:
            return no_update, no_update, str(exc), no_update, no_update
        table = readout_table(r)
        # The P_FA slider stops at its minimum when H0 and H1 separate so well that P_FA underflows.
        pfa_out = round(math.log10(max(r.p_fa, 10.0**PFA_SLIDER_MIN)), 2) if by_pd else no_update
        pd_out = round(min(max(r.p_d, 0.01), 0.99), 2) if (r.p_d is not None and not by_pd) else no_update
        if only_triggered_by("pfa-slider.value", "pd-slider.value"):
            weibull, trace = Patch(), Patch()
            weibull["layout"]["shapes"][0] = tuning_figures.threshold_line_vertical(r.h)
            trace["layout"]["shapes"][0] = tuning_figures.threshold_line_horizontal(r.h)
            return weibull, trace, table, pfa_out, pd_out
        samples = [(probability_points(engine.core, g_h0, "H0 (calibration)"), fitted_line(fits.h0))]
        if g_h1.size:
            samples.append((probability_points(engine.core, g_h1, "H1 (selected)"), fitted_line(fits.h1)))
        return (
            tuning_figures.weibull_figure(samples, r.h, label),
            tuning_figures.statistic_time_figure(d.time_s, g, r.h, label, result.interval_s, h1),
            table,
            pfa_out,
            pd_out,
        )
