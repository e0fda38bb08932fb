"""The evaluation view's callbacks: load a folder (its kind, variants and detectors), then draw."""

from __future__ import annotations

from dash import Dash, Input, Output, no_update

from drilldiag.vocabulary import MAGNITUDE_UNITS

from ...figures import evaluation as figures
from .ids import EvaluationIds
from .source import EVALUATE, SourceError, load_source

#: Variants shown when a result is loaded: the first few (the tables list base variants first).
SHOWN_AT_LOAD = 3
HIDDEN = {"display": "none"}


def register(app: Dash) -> None:
    @app.callback(
        Output(EvaluationIds.SOURCE, "data"),
        Output(EvaluationIds.STATUS, "children"),
        Output(EvaluationIds.VARIANTS, "options"),
        Output(EvaluationIds.VARIANTS, "value"),
        Output(EvaluationIds.DETECTOR, "options"),
        Output(EvaluationIds.DETECTOR, "value"),
        Input(EvaluationIds.LOAD, "n_clicks"),
        Input(EvaluationIds.FOLDER, "value"),
        prevent_initial_call=True,
    )
    def load(_clicks, folder):
        if not folder:
            return no_update, "Give a result folder.", [], [], [], None
        try:
            source = load_source(folder)
        except SourceError as exc:
            return None, str(exc), [], [], [], None
        variants, detectors = source.variants, source.detectors
        if source.kind == EVALUATE:
            status = f"evaluate result: {len(variants)} variants with incident runs, {source.folder}"
        else:
            status = f"batch run: {len(source.tables['summary'])} logs, {source.folder}"
        return (
            str(source.folder),
            status,
            variants,
            variants[:SHOWN_AT_LOAD],
            detectors,
            detectors[0] if detectors else None,
        )

    @app.callback(
        Output(EvaluationIds.FLEET, "figure"),
        Output(EvaluationIds.FLEET, "style"),
        Output(EvaluationIds.DETECTION, "figure"),
        Output(EvaluationIds.DELAY, "figure"),
        Output(EvaluationIds.ROC, "figure"),
        Output(EvaluationIds.FALSE_ALARM_MAP, "figure"),
        Input(EvaluationIds.SOURCE, "data"),
        Input(EvaluationIds.VARIANTS, "value"),
        Input(EvaluationIds.DETECTOR, "value"),
    )
    def draw(folder, variants, detector):
        if not folder:
            return (no_update,) * 6
        try:
            source = load_source(folder)
        except SourceError:
            return (no_update,) * 6
        if source.kind != EVALUATE:
            empty = figures.empty("An evaluate result draws P_D, delays, the ROC and the false-alarm map")
            return figures.fleet_figure(source.tables["summary"]), {}, empty, empty, empty, empty
        t, variants = source.tables, variants or []
        return (
            no_update,
            HIDDEN,
            figures.detection_figure(t["detection"], MAGNITUDE_UNITS, variants),
            figures.delay_figure(t["delays"], variants),
            figures.roc_figure(t["roc"], variants),
            figures.false_alarm_map(t["false_alarms"], detector) if detector else figures.empty("No H0 runs"),
        )
