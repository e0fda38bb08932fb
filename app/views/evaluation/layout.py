"""The evaluation view: a result folder, the variants and detector to compare, and the figures."""

from __future__ import annotations

from dash import dcc, html

from ..widgets import field, graph
from .ids import EvaluationIds


def _hidden(component):
    component.style = {"display": "none"}
    return component


def evaluation_view() -> html.Div:
    return html.Div(
        children=[
            html.P(
                "Choose the detection window N_D and P_FA on many logs: give the folder of a "
                "`drilldiag evaluate` result (results/evaluation/<spec>) or of a `drilldiag batch` run "
                "(its --out folder). Compare variants (detector/threshold method/N_D/P_FA) on P_D against "
                "incident size, detection delay and the ROC; the map shows the false alarms per hour that "
                "each N_D and P_FA gave on the incident-free logs.",
                className="hint",
            ),
            html.Div(
                className="row",
                children=[
                    field(
                        "Result folder",
                        dcc.Input(
                            id=EvaluationIds.FOLDER,
                            type="text",
                            debounce=True,
                            placeholder="results/evaluation/full",
                            style={"width": "420px"},
                        ),
                    ),
                    html.Button("Load", id=EvaluationIds.LOAD, n_clicks=0),
                    html.Span(id=EvaluationIds.STATUS, className="hint"),
                ],
            ),
            dcc.Store(id=EvaluationIds.SOURCE),
            html.Div(
                className="row",
                children=[
                    field(
                        "Variants",
                        dcc.Dropdown(id=EvaluationIds.VARIANTS, multi=True, style={"width": "560px"}),
                    ),
                    field(
                        "False-alarm map of",
                        dcc.Dropdown(id=EvaluationIds.DETECTOR, clearable=False, style={"width": "160px"}),
                    ),
                ],
            ),
            _hidden(graph(EvaluationIds.FLEET)),  # shown for a batch output
            graph(EvaluationIds.DETECTION),
            html.Div(
                className="row",
                children=[
                    html.Div(graph(EvaluationIds.DELAY), style={"flex": "1"}),
                    html.Div(graph(EvaluationIds.ROC), style={"flex": "1"}),
                ],
            ),
            graph(EvaluationIds.FALSE_ALARM_MAP),
        ]
    )
