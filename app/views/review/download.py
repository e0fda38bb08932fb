"""The review view's "Download report" button: the run on show as one self-contained HTML file
(app/report/, built through the engine), with the reviews the review log holds for that run."""

from __future__ import annotations

from dash import Dash, Input, Output, State, dcc, html, no_update

from ...engine import Engine
from ..feedback import plain_error
from ..ids import PageIds
from .ids import ReviewIds


def download_controls() -> html.Span:
    return html.Span(
        [
            html.Button(
                "Download report",
                id=ReviewIds.DOWNLOAD_REPORT,
                title="One HTML file: opens offline, prints to PDF",
            ),
            dcc.Download(id=ReviewIds.REPORT_FILE),
            html.Span(id=ReviewIds.REPORT_STATUS, className="hint"),
        ]
    )


def register(app: Dash, engine: Engine) -> None:
    @app.callback(
        output={
            "file": Output(ReviewIds.REPORT_FILE, "data"),
            "status": Output(ReviewIds.REPORT_STATUS, "children"),
        },
        inputs={"clicks": Input(ReviewIds.DOWNLOAD_REPORT, "n_clicks")},
        state={"run_data": State(PageIds.RUN, "data")},
        prevent_initial_call=True,
    )
    def download_report(clicks, run_data):
        """The report of the run on show, as a file the browser saves."""
        if not clicks:
            return {"file": no_update, "status": no_update}
        if not run_data:
            return {"file": no_update, "status": "Run a diagnosis first: the report is of the run on show."}
        try:
            name, page = engine.report(run_data["key"], engine.reviews_for(run_data["key"]))
        except Exception as exc:  # shown in plain words, never as a traceback
            return {"file": no_update, "status": plain_error(exc)}
        return {"file": dcc.send_string(page, name, type="text/html"), "status": f"Report saved as {name}."}
