"""The Live view's callbacks: Start makes a board for the chosen log (server-side, keyed by a random
session key in the browser's store), each tick of the timer moves it on by speed × tick of log time and
redraws, Acknowledge marks the events seen, Stop pauses the timer."""

from __future__ import annotations

import uuid

from dash import Dash, Input, Output, State, no_update

from drilldiag.errors import DrilldiagError

from ...engine import Engine
from ...figures.live import live_figure
from ..ids import PageIds
from .board import LiveBoard
from .ids import LiveIds
from .layout import FOLLOW_PREFIX, TICK_MS, banner_view, live_choices, rig_state_text, status_text

#: Most rows one tick diagnoses (50× of a 10 Hz log is 500 a second): a slower machine replays slower.
MAX_ROWS_PER_TICK = 600


def register(app: Dash, engine: Engine) -> None:
    @app.callback(Output(LiveIds.SOURCE, "options"), Input(PageIds.RUN, "data"))
    def choices(run_data):
        return live_choices(engine, run_data)

    @app.callback(
        output={
            "session": Output(LiveIds.SESSION, "data"),
            "stopped": Output(LiveIds.TICK, "disabled"),
            "status": Output(LiveIds.STATUS, "children"),
        },
        inputs={"clicks": Input(LiveIds.START, "n_clicks")},
        state={"source": State(LiveIds.SOURCE, "value")},
        prevent_initial_call=True,
    )
    def start(clicks, source):
        if not source:
            return {"session": None, "stopped": True, "status": "Choose a log first."}
        try:
            replay = (
                engine.live_follow(source.removeprefix(FOLLOW_PREFIX))
                if source.startswith(FOLLOW_PREFIX)
                else engine.live_replay(source)
            )
        except DrilldiagError as exc:
            return {"session": None, "stopped": True, "status": f"Cannot start: {exc}"}
        key = uuid.uuid4().hex
        label = engine.label(source.removeprefix(FOLLOW_PREFIX))
        board = engine.live_session(key, lambda: LiveBoard(replay, label))
        return {"session": {"key": key}, "stopped": False, "status": status_text(board, 0, False)}

    @app.callback(
        output={
            "banner": Output(LiveIds.BANNER, "children"),
            "banner_class": Output(LiveIds.BANNER, "className"),
            "rig": Output(LiveIds.RIG_STATE, "children"),
            "status": Output(LiveIds.STATUS, "children", allow_duplicate=True),
            "figure": Output(LiveIds.FIGURE, "figure"),
            "stopped": Output(LiveIds.TICK, "disabled", allow_duplicate=True),
        },
        inputs={"ticks": Input(LiveIds.TICK, "n_intervals")},
        state={"session": State(LiveIds.SESSION, "data"), "speed": State(LiveIds.SPEED, "value")},
        prevent_initial_call=True,
    )
    def tick(ticks, session, speed):
        try:
            board = engine.live_session((session or {}).get("key", ""))
        except DrilldiagError as exc:
            return {
                **dict.fromkeys(("banner", "banner_class", "rig", "figure"), no_update),
                "status": str(exc),
                "stopped": True,
            }
        if not board.lock.acquire(blocking=False):
            return dict.fromkeys(("banner", "banner_class", "rig", "status", "figure", "stopped"), no_update)
        try:
            board.advance(speed * TICK_MS / 1000.0, MAX_ROWS_PER_TICK)
            banner, banner_class = banner_view(board.banner, board.time_s, engine.well.segment_bounds_m)
            done = board.source.done
            return {
                "banner": banner,
                "banner_class": banner_class,
                "rig": rig_state_text(board.rig_state),
                "status": status_text(board, speed, done),
                "figure": live_figure(
                    board.history(), board.source.thresholds, [c.event for c in board.events]
                ),
                "stopped": done,
            }
        finally:
            board.lock.release()

    @app.callback(
        output={
            "banner": Output(LiveIds.BANNER, "children", allow_duplicate=True),
            "banner_class": Output(LiveIds.BANNER, "className", allow_duplicate=True),
        },
        inputs={"clicks": Input(LiveIds.ACKNOWLEDGE, "n_clicks")},
        state={"session": State(LiveIds.SESSION, "data")},
        prevent_initial_call=True,
    )
    def acknowledge(clicks, session):
        try:
            board = engine.live_session((session or {}).get("key", ""))
        except DrilldiagError:
            return {"banner": no_update, "banner_class": no_update}
        with board.lock:
            board.acknowledge()
            if not board.source.done:
                # The next tick draws it. A tick computed just before this click may still be on its way,
                # and a banner sent from here too would be overwritten by it, the alarm shown again.
                return {"banner": no_update, "banner_class": no_update}
            banner, banner_class = banner_view(board.banner, board.time_s, engine.well.segment_bounds_m)
        return {"banner": banner, "banner_class": banner_class}

    @app.callback(
        Output(LiveIds.TICK, "disabled", allow_duplicate=True),
        Input(LiveIds.STOP, "n_clicks"),
        prevent_initial_call=True,
    )
    def stop(clicks):
        return True
