"""The review on each event row: a label (confirmed / false alarm / unsure) and a note, saved in the
review log (drilldiag.reviews) as soon as they change, with who and when."""

from __future__ import annotations

from dash import MATCH, Dash, Input, Output, State, ctx, dcc, html, no_update

from drilldiag.reviews import LABELS, EventReview

from ...engine import Engine
from ..ids import PageIds
from .ids import ReviewIds
from .reviewer import reviewer_name

LABEL_NAMES = {"confirmed": "Confirmed", "false_alarm": "False alarm", "unsure": "Unsure"}


def review_status(review: EventReview | None) -> str:
    """One line under the controls: who labelled the event and when, or where the label came from."""
    if review is None or review.label is None:
        return ""
    when = review.at.strftime("%Y-%m-%d %H:%M UTC") if review.at else ""
    if review.inherited:
        return f"Inherited from a run with other settings ({review.by}, {when})"
    return f"Saved: {review.by}, {when}"


def review_cells(index: int, review: EventReview | None) -> list[html.Td]:
    """The label and note cells of event row ``index``, showing its recorded review."""
    return [
        html.Td(
            dcc.Dropdown(
                id=ReviewIds.of_event(ReviewIds.EVENT_LABEL, index),
                options=[{"label": LABEL_NAMES[k], "value": k} for k in LABELS],
                value=review.label if review else None,
                placeholder="Not reviewed",
                clearable=False,
                searchable=False,
                className="event-label",
            )
        ),
        html.Td(
            [
                dcc.Input(
                    id=ReviewIds.of_event(ReviewIds.EVENT_NOTE, index),
                    value=review.note if review else "",
                    placeholder="Note",
                    debounce=True,
                    className="event-note",
                ),
                html.Div(
                    review_status(review),
                    id=ReviewIds.of_event(ReviewIds.EVENT_REVIEW_STATUS, index),
                    className="hint",
                ),
            ]
        ),
    ]


def register(app: Dash, engine: Engine) -> None:
    @app.callback(
        Output(ReviewIds.of_event(ReviewIds.EVENT_REVIEW_STATUS, MATCH), "children"),
        inputs={
            "label": Input(ReviewIds.of_event(ReviewIds.EVENT_LABEL, MATCH), "value"),
            "note": Input(ReviewIds.of_event(ReviewIds.EVENT_NOTE, MATCH), "value"),
        },
        state={"run_data": State(PageIds.RUN, "data")},
        prevent_initial_call=True,
    )
    def save_review(label, note, run_data):
        """A changed label or note is saved at once (a note waits for its label)."""
        if not run_data or not isinstance(ctx.triggered_id, dict):
            return no_update
        if label is None:
            return "Choose a label to save the note."
        index = ctx.triggered_id["index"]
        return review_status(engine.label_event(run_data["key"], index, label, note or "", reviewer_name()))
