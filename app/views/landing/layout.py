"""The landing view: what drilldiag does, and a card per bundled case."""

from __future__ import annotations

from dash import html

from drilldiag.errors import DrilldiagError

from ...engine import Case, Engine
from .ids import LandingIds


def _card(case: Case, story: str) -> html.Div:
    return html.Div(
        className="case",
        children=[
            html.H3(case.title),
            html.P(case.story or story),
            html.Button("Open", id=LandingIds.open_case(case.name), className="primary"),
        ],
    )


def _library_story(engine: Engine, case: Case) -> str:
    choice = engine.choice(case.name)
    truth = ", with a truth file" if choice.truth else ""
    return f"Your log, diagnosed with the well of its {choice.well_source}{truth}."


def landing_view(engine: Engine) -> html.Div:
    cards = [_card(case, "A bundled log.") for case in engine.cases()]
    try:
        library = [_card(case, _library_story(engine, case)) for case in engine.library_cases()]
    except DrilldiagError as exc:  # a bad index.json in the library: said, and the page still loads
        library = [html.P(str(exc), className="message error")]
    return html.Div(
        className="landing",
        children=[
            html.P(
                "drilldiag detects, classifies and locates downhole incidents in managed-pressure-drilling "
                "logs: an adaptive observer estimates friction and flow parameters, and a t-distribution "
                "GLRT tells when they leave their normal range. Pick a case to see it diagnosed.",
                className="lead",
            ),
            # Your own logs first: a server started with --library is there for them.
            *(
                [html.H2(f"Your library ({engine.library.root})"), html.Div(library, className="cases")]
                if engine.library.root
                else []
            ),
            *([html.H2("Bundled cases")] if engine.library.root else []),
            html.Div(
                cards or [html.P(f"No bundled logs found in {engine.sample_dir}. Upload one on the left.")],
                className="cases",
            ),
        ],
    )
