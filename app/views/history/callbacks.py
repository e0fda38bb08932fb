"""The History view's callbacks: the filtered events, their false-alarm rate, and the CSV download."""

from __future__ import annotations

from dash import Dash, Input, Output, State, dcc, no_update

from drilldiag.reviews import false_alarm_rate

from ...engine import Engine
from ..ids import PageIds, Tab
from .filters import choices, counted, csv_text, rate_text, select_events
from .ids import HistoryIds
from .layout import MAX_ROWS, history_table

#: The filters, by the name of their value in the callbacks.
FILTERS = {"wells": HistoryIds.WELL, "types": HistoryIds.TYPE, "labels": HistoryIds.LABEL}


def register(app: Dash, engine: Engine) -> None:
    filter_inputs = {name: Input(id_, "value") for name, id_ in FILTERS.items()}
    filter_states = {name: State(id_, "value") for name, id_ in FILTERS.items()}
    dates = {"start_date": HistoryIds.DATES, "end_date": HistoryIds.DATES}

    @app.callback(
        output={
            "table": Output(HistoryIds.TABLE, "children"),
            "rate": Output(HistoryIds.RATE, "children"),
            "count": Output(HistoryIds.COUNT, "children"),
            "wells": Output(HistoryIds.WELL, "options"),
        },
        inputs={
            "tab": Input(PageIds.TABS, "value"),
            **filter_inputs,
            **{k: Input(v, k) for k, v in dates.items()},
        },
    )
    def history(tab, wells, types, labels, start_date, end_date):
        """Read the review log when the tab opens or a filter changes."""
        if tab != Tab.HISTORY:
            return {"table": no_update, "rate": no_update, "count": no_update, "wells": no_update}
        recorded = engine.reviews.events()
        shown = select_events(recorded, wells, types, labels, start_date, end_date)
        all_wells, _ = choices(recorded)
        logs = counted(len({(e.log, e.log_hash) for e in shown}), "log")
        count = f"{counted(len(shown), 'event')} of {logs}"
        if len(shown) > MAX_ROWS:
            count += f" (the latest {MAX_ROWS} shown)"
        return {
            "table": history_table(shown),
            "rate": rate_text(false_alarm_rate(shown)),
            "count": count + ".",
            "wells": [{"label": w, "value": w} for w in all_wells],
        }

    @app.callback(
        Output(HistoryIds.DOWNLOAD, "data"),
        inputs={"clicks": Input(HistoryIds.EXPORT, "n_clicks")},
        state={**filter_states, **{k: State(v, k) for k, v in dates.items()}},
        prevent_initial_call=True,
    )
    def export(clicks, wells, types, labels, start_date, end_date):
        """The filtered events as CSV (all of them, not only the rows drawn)."""
        shown = select_events(engine.reviews.events(), wells, types, labels, start_date, end_date)
        return dcc.send_string(csv_text(shown), "drilldiag_reviews.csv")
