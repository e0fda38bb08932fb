"""Small layout pieces every view uses: labelled fields, number boxes, graphs and the legend strip."""

from __future__ import annotations

from dash import dcc, html

from drilldiag.vocabulary import INCIDENT_TYPES

from .. import style

GRAPH_CONFIG = {"displaylogo": False, "modeBarButtonsToRemove": ["lasso2d"], "responsive": True}


def field(label: str, control) -> html.Label:
    return html.Label([html.Span(label, className="field-label"), control], className="field")


def number(id_: str, value, **kwargs) -> dcc.Input:
    return dcc.Input(id=id_, value=value, debounce=True, className="number", **kwargs)


def slider(id_: str, low: float, high: float, step: float, value: float, updatemode: str, **kwargs):
    """A slider without Dash 4's number box (it commits on blur, which reads as a slider that lags)."""
    return dcc.Slider(
        id=id_,
        min=low,
        max=high,
        step=step,
        value=value,
        updatemode=updatemode,
        allow_direct_input=False,
        **kwargs,
    )


def graph(id_: str, height: int | None = None) -> dcc.Graph:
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
