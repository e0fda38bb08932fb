"""The panel: log choice and upload, the H0 interval strip, detection settings, run and cancel."""

from __future__ import annotations

from dash import dcc, html

from drilldiag.pipeline.settings import DiagnoserSettings
from drilldiag.vocabulary import DETECTOR_LABELS, ISOLATION_RULES

from ... import style
from ..widgets import field, number
from .ids import SettingsIds
from .parsing import MEGABYTE


def _choices(id_: str, value: str, labels: dict[str, str]) -> dcc.RadioItems:
    return dcc.RadioItems(
        id=id_, value=value, inline=True, options=[{"label": f" {v}", "value": k} for k, v in labels.items()]
    )


def settings_panel(max_upload_bytes: int) -> html.Aside:
    d = DiagnoserSettings()
    return html.Aside(
        className="panel",
        children=[
            html.H2("Log"),
            dcc.Dropdown(
                id=SettingsIds.LOG, options=[], placeholder="Choose a bundled or library log", clearable=False
            ),
            dcc.Upload(
                id=SettingsIds.UPLOAD,
                max_size=max_upload_bytes,
                className="upload",
                children=html.Div(
                    [
                        "Drop a log here or ",
                        html.A("choose a file"),
                        html.Br(),
                        html.Small(
                            f"CSV, Parquet, LAS or WITSML (.xml), up to {max_upload_bytes / MEGABYTE:.3g} "
                            "MB, read with the well and mapping below; longer logs open from the library",
                            # assets/upload_limit.js reads it to say why a too-large file is refused
                            **{"data-max-bytes": max_upload_bytes},
                        ),
                    ]
                ),
            ),
            html.Div(id=SettingsIds.DATA_MESSAGE, className="message", role="status"),
            field("Well", dcc.Dropdown(id=SettingsIds.WELL, options=[], clearable=False)),
            html.Div(id=SettingsIds.WELL_TEXT, className="hint", role="status"),
            field("Channel mapping", dcc.Dropdown(id=SettingsIds.MAPPING, options=[], clearable=False)),
            html.Div(
                className="row",
                children=[
                    dcc.Upload(
                        id=SettingsIds.WELL_UPLOAD,
                        className="upload small",
                        children=html.Div(["Upload a ", html.A("well file"), " (.toml)"]),
                    ),
                    dcc.Upload(
                        id=SettingsIds.MAPPING_UPLOAD,
                        className="upload small",
                        children=html.Div(["Upload a ", html.A("mapping file"), " (.toml)"]),
                    ),
                ],
            ),
            html.H2("Calibration (H0) interval"),
            html.P(
                "Drag across the strip, or type the times, to choose an incident-free stretch.",
                className="hint",
            ),
            dcc.Graph(id=SettingsIds.OVERVIEW, config={"displayModeBar": False}, style={"height": "130px"}),
            html.Div(
                className="row",
                children=[
                    field("Start [s]", number(SettingsIds.CAL_START, None, type="number")),
                    field("End [s]", number(SettingsIds.CAL_END, None, type="number")),
                ],
            ),
            html.H2("Detection settings"),
            html.Div(
                className="row",
                children=[
                    field(
                        "Window N_D [samples]",
                        number(
                            SettingsIds.WINDOW_DETECTION, d.window_detection, type="number", min=2, step=1
                        ),
                    ),
                    field(
                        "Window N_I [samples]",
                        number(
                            SettingsIds.WINDOW_LOCALIZATION,
                            d.window_localization,
                            type="number",
                            min=2,
                            step=1,
                        ),
                    ),
                ],
            ),
            html.Div(
                className="row",
                children=[
                    field(
                        "P_FA,D per sample",
                        number(SettingsIds.P_FA_DETECTION, f"{d.p_fa_detection:g}", type="text"),
                    ),
                    field(
                        "P_FA,I per sample",
                        number(SettingsIds.P_FA_LOCALIZATION, f"{d.p_fa_localization:g}", type="text"),
                    ),
                ],
            ),
            field(
                "Detector",
                _choices(
                    SettingsIds.DETECTOR,
                    d.detector,
                    {k: DETECTOR_LABELS[k] for k in style.DASHBOARD_DETECTORS},
                ),
            ),
            field(
                "Isolation rule",
                _choices(
                    SettingsIds.ISOLATION, d.isolation, {k: style.ISOLATION_NAMES[k] for k in ISOLATION_RULES}
                ),
            ),
            html.Div(
                className="row",
                children=[
                    html.Button("Run diagnosis", id=SettingsIds.RUN_BUTTON, className="primary"),
                    html.Button("Cancel", id=SettingsIds.CANCEL_BUTTON, disabled=True),
                ],
            ),
            html.Div(id=SettingsIds.RUN_PROGRESS, className="hint"),
            html.Div(id=SettingsIds.RUN_STATUS, className="message", role="status"),
        ],
    )
