"""The landing view: what drilldiag does, and a card per bundled case."""

from __future__ import annotations

from dash import html

from ...engine import Engine
from .ids import LandingIds


def landing_view(engine: Engine) -> html.Div:
    cards = [
        html.Div(
            className="case",
            children=[
                html.H3(case.title),
                html.P(case.story or "A bundled log."),
                html.Button("Open", id=LandingIds.open_case(case.name), className="primary"),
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
