"""Page layout: a data-and-settings panel beside four tabs (Cases, Review, Tuning, Schematic).

Only ids and settings live in the browser (dcc.Store "run" holds a run key and a log id).
"""

from __future__ import annotations

from dash import dcc, html

from app import style
from app.engine import Engine
from app.tuning import STATISTICS
from drilldiag.pipeline.settings import DiagnoserSettings
from drilldiag.vocabulary import INCIDENT_TYPES

UPLOAD_LIMIT_MB = 10
UPLOAD_LIMIT_BYTES = UPLOAD_LIMIT_MB * 1024 * 1024
PFA_SLIDER_MIN = -10
GRAPH_CONFIG = {"displaylogo": False, "modeBarButtonsToRemove": ["lasso2d"], "responsive": True}


def _field(label: str, control) -> html.Label:
    return html.Label([html.Span(label, className="field-label"), control], className="field")


def _number(id_: str, value, **kwargs) -> dcc.Input:
    return dcc.Input(id=id_, value=value, debounce=True, className="number", **kwargs)


def settings_panel() -> html.Aside:
    d = DiagnoserSettings()
    return html.Aside(
        className="panel",
        children=[
            html.H2("Log"),
            dcc.Dropdown(id="log", options=[], placeholder="Choose a bundled log", clearable=False),
            dcc.Upload(
                id="upload",
                max_size=UPLOAD_LIMIT_BYTES,
                className="upload",
                children=html.Div(
                    [
                        "Drop a log here or ",
                        html.A("choose a file"),
                        html.Br(),
                        html.Small(f"CSV, Parquet or LAS, up to {UPLOAD_LIMIT_MB} MB"),
                    ]
                ),
            ),
            html.Div(id="data-message", className="message", role="status"),
            html.H2("Calibration (H0) interval"),
            html.P(
                "Drag across the strip, or type the times, to choose an incident-free stretch.",
                className="hint",
            ),
            dcc.Graph(id="overview", config={"displayModeBar": False}, style={"height": "130px"}),
            html.Div(
                className="row",
                children=[
                    _field("Start [s]", _number("cal-start", None, type="number")),
                    _field("End [s]", _number("cal-end", None, type="number")),
                ],
            ),
            html.H2("Detection settings"),
            html.Div(
                className="row",
                children=[
                    _field(
                        "Window N_D [samples]",
                        _number("n-d", d.window_detection, type="number", min=2, step=1),
                    ),
                    _field(
                        "Window N_I [samples]",
                        _number("n-i", d.window_localization, type="number", min=2, step=1),
                    ),
                ],
            ),
            html.Div(
                className="row",
                children=[
                    _field("P_FA,D per sample", _number("pfa-d", f"{d.p_fa_detection:g}", type="text")),
                    _field("P_FA,I per sample", _number("pfa-i", f"{d.p_fa_localization:g}", type="text")),
                ],
            ),
            _field(
                "Detector",
                dcc.RadioItems(
                    id="detector",
                    value=d.detector,
                    inline=True,
                    options=[
                        {"label": " t-GLRT", "value": "t"},
                        {"label": " Gaussian GLRT", "value": "gaussian"},
                    ],
                ),
            ),
            _field(
                "Isolation rule",
                dcc.RadioItems(
                    id="isolation",
                    value=d.isolation,
                    inline=True,
                    options=[
                        {"label": " likelihood", "value": "likelihood"},
                        {"label": " paper eq. 19", "value": "paper"},
                    ],
                ),
            ),
            html.Div(
                className="row",
                children=[
                    html.Button("Run diagnosis", id="run-button", className="primary"),
                    html.Button("Cancel", id="cancel-button", disabled=True),
                ],
            ),
            html.Div(id="run-progress", className="hint"),
            html.Div(id="run-status", className="message", role="status"),
        ],
    )


def landing_view(engine: Engine) -> html.Div:
    cards = [
        html.Div(
            className="case",
            children=[
                html.H3(case.title),
                html.P(case.story or "A bundled log."),
                html.Button("Open", id={"type": "open-case", "name": case.name}, className="primary"),
            ],
        )
        for case in engine.cases()
    ]
    return html.Div(
        className="landing",
        children=[
            html.P(
                "drilldiag detects, classifies and locates downhole incidents in managed-pressure-drilling "
                "logs: an adaptive observer estimates friction and flow parameters, and a t-distribution "
                "GLRT tells when they leave their normal range. Pick a case to see it diagnosed.",
                className="lead",
            ),
            html.Div(
                cards or [html.P(f"No bundled logs found in {engine.sample_dir}. Upload one on the left.")],
                className="cases",
            ),
        ],
    )


def _graph(id_: str, height: int | None = None) -> dcc.Graph:
    return dcc.Graph(id=id_, config=GRAPH_CONFIG, style={"height": f"{height}px"} if height else {})


def legend_strip() -> html.Div:
    return html.Div(
        className="legend",
        children=[
            html.Span(
                [
                    html.Span(className="swatch", style={"background": style.event_colour(k)}),
                    style.event_name(k),
                ],
                className="legend-item",
            )
            for k in INCIDENT_TYPES
        ],
    )


def review_view() -> html.Div:
    return html.Div(
        children=[
            legend_strip(),
            html.Div(
                className="row",
                children=[
                    html.H2("Events"),
                    html.Button("Show the whole log", id="reset-zoom"),
                    html.Span(id="review-range", className="hint"),
                ],
            ),
            html.Div(id="events-table", className="events"),
            _graph("fig-stats"),
            _graph("fig-params"),
            _graph("fig-measured"),
        ]
    )


def tuning_view() -> html.Div:
    return html.Div(
        children=[
            html.P(
                "Fit Weibull laws to g under H0 (the calibration interval) and under H1 (an interval with an "
                "incident; click an event row to use it), then move P_FA or P_D to see the threshold and its "
                "consequences. Window lengths N_D and N_I are in the settings panel: changing them re-runs "
                "the detection.",
                className="hint",
            ),
            html.Div(
                className="row",
                children=[
                    _field(
                        "Statistic",
                        dcc.Dropdown(
                            id="tune-stat",
                            value="g_det_t",
                            clearable=False,
                            style={"width": "260px"},
                            options=[
                                {"label": label, "value": col} for col, (label, _) in STATISTICS.items()
                            ],
                        ),
                    ),
                    _field("H1 start [s]", _number("h1-start", None, type="number")),
                    _field("H1 end [s]", _number("h1-end", None, type="number")),
                ],
            ),
            html.Div(
                className="sliders",
                children=[
                    _field(
                        "False-alarm probability per sample, log10 P_FA",
                        dcc.Slider(
                            id="pfa-slider",
                            min=PFA_SLIDER_MIN,
                            max=-1,
                            step=0.1,
                            value=-6,
                            updatemode="drag",
                            marks={i: f"1e{i}" for i in range(PFA_SLIDER_MIN, 0)},
                            allow_direct_input=False,
                        ),
                    ),
                    _field(
                        "Detection probability P_D (needs an H1 interval)",
                        dcc.Slider(
                            id="pd-slider",
                            min=0.01,
                            max=0.99,
                            step=0.01,
                            value=0.5,
                            updatemode="drag",
                            marks={v / 10: f"{v / 10:g}" for v in range(1, 10)},
                            allow_direct_input=False,
                        ),
                    ),
                ],
            ),
            html.Div(
                className="two",
                children=[_graph("fig-weibull"), html.Div(id="readouts", className="readouts")],
            ),
            _graph("fig-tune-g"),
        ]
    )


def schematic_view() -> html.Div:
    return html.Div(
        children=[
            legend_strip(),
            html.P(
                "Move the time slider, click a time in the review plots, or click an event row.",
                className="hint",
            ),
            dcc.Slider(
                id="time-slider",
                min=0,
                max=1,
                step=1,
                value=0,
                updatemode="mouseup",
                allow_direct_input=False,
            ),
            html.Div(id="schematic-time", className="clock"),
            _graph("fig-schematic"),
        ]
    )


def build_layout(engine: Engine) -> html.Div:
    return html.Div(
        className="page",
        children=[
            dcc.Location(id="url", refresh=False),
            dcc.Store(id="run"),
            dcc.Store(id="x-range"),
            dcc.Store(id="drawn"),
            dcc.Store(id="query"),
            html.Header(
                className="header",
                children=[
                    html.H1("drilldiag"),
                    html.Span(
                        "Downhole incident diagnosis for managed-pressure drilling", className="tagline"
                    ),
                ],
            ),
            html.Div(
                className="main",
                children=[
                    settings_panel(),
                    html.Main(
                        className="content",
                        children=[
                            dcc.Tabs(
                                id="tabs",
                                value="cases",
                                children=[
                                    dcc.Tab(label="Cases", value="cases", children=landing_view(engine)),
                                    dcc.Tab(label="Review", value="review", children=review_view()),
                                    dcc.Tab(label="Tuning", value="tuning", children=tuning_view()),
                                    dcc.Tab(label="Schematic", value="schematic", children=schematic_view()),
                                ],
                            ),
                        ],
                    ),
                ],
            ),
        ],
    )
