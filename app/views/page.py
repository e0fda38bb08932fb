"""The page: the data-and-settings panel beside the tabs (Cases, Review, Tuning, Schematic, History, Live,
Evaluation), the stores every view reads, and every view's callbacks registered on the app being built.

Only ids and settings live in the browser (the ``run`` store holds a run key and a log id).
"""

from __future__ import annotations

from dash import Dash, dcc, html

from ..engine import Engine
from .evaluation import callbacks as evaluation_callbacks
from .evaluation.layout import evaluation_view
from .history import callbacks as history_callbacks
from .history.layout import history_view
from .ids import PageIds, Tab
from .landing.layout import landing_view
from .live import callbacks as live_callbacks
from .live.layout import live_choices, live_view
from .review import callbacks as review_callbacks
from .review import download as review_download
from .review.layout import review_view
from .schematic import callbacks as schematic_callbacks
from .schematic.layout import schematic_view
from .settings import callbacks as settings_callbacks
from .settings.layout import settings_panel
from .tuning import callbacks as tuning_callbacks
from .tuning.layout import tuning_view


def build_layout(engine: Engine) -> html.Div:
    return html.Div(
        className="page",
        children=[
            dcc.Location(id=PageIds.URL, refresh=False),
            dcc.Store(id=PageIds.RUN),
            dcc.Store(id=PageIds.X_RANGE),
            dcc.Store(id=PageIds.DRAWN),
            dcc.Store(id=PageIds.ROW_CURSOR),
            dcc.Store(id=PageIds.QUERY),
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
                    settings_panel(engine.max_upload_bytes),
                    html.Main(
                        className="content",
                        children=[
                            dcc.Tabs(
                                id=PageIds.TABS,
                                value=Tab.CASES,
                                children=[
                                    dcc.Tab(label="Cases", value=Tab.CASES, children=landing_view(engine)),
                                    dcc.Tab(label="Review", value=Tab.REVIEW, children=review_view()),
                                    dcc.Tab(label="Tuning", value=Tab.TUNING, children=tuning_view()),
                                    dcc.Tab(
                                        label="Schematic", value=Tab.SCHEMATIC, children=schematic_view()
                                    ),
                                    dcc.Tab(label="History", value=Tab.HISTORY, children=history_view()),
                                    dcc.Tab(
                                        label="Live",
                                        value=Tab.LIVE,
                                        children=live_view(live_choices(engine, None)),
                                    ),
                                    dcc.Tab(
                                        label="Evaluation", value=Tab.EVALUATION, children=evaluation_view()
                                    ),
                                ],
                            ),
                        ],
                    ),
                ],
            ),
        ],
    )


def register_callbacks(app: Dash, engine: Engine, background_manager) -> None:
    """Every view's callbacks, on ``app`` (never Dash's global registry: see docs/dashboard.md)."""
    settings_callbacks.register(app, engine, background_manager)
    review_callbacks.register(app, engine)
    review_download.register(app, engine)
    tuning_callbacks.register(app, engine)
    schematic_callbacks.register(app, engine)
    history_callbacks.register(app, engine)
    live_callbacks.register(app, engine)
    evaluation_callbacks.register(app)
