"""The schematic view: legend strip, time slider, the time read-out and the drawing."""

from __future__ import annotations

from dash import html

from ..widgets import graph, legend_strip, slider
from .ids import SchematicIds


def schematic_view() -> html.Div:
    return html.Div(
        children=[
            legend_strip(),
            html.P(
                "Move the time slider, click a time in the review plots, or click an event row.",
                className="hint",
            ),
            slider(SchematicIds.TIME_SLIDER, 0, 1, 1, 0, "mouseup"),
            html.Div(id=SchematicIds.TIME_TEXT, className="clock"),
            graph(SchematicIds.FIGURE),
        ]
    )
