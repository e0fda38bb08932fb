"""The Live view: the board's rolling history and banner rules, the banner and status texts, the rolling
figure, and Start / tick / Acknowledge through Dash's endpoint on the stand-in core."""

from __future__ import annotations

import math

import pytest
from drilldiag_app.figures.live import live_figure, live_rows
from drilldiag_app.views.live.board import LiveBoard
from drilldiag_app.views.live.ids import LiveIds
from drilldiag_app.views.live.layout import banner_view, live_choices, status_text

from drilldiag.detection.events import Event
from drilldiag.live.changes import EventChange
from drilldiag.live.incremental import LiveUpdate
from drilldiag.pipeline.stream import StreamStep

LOSS = Event("lost_circulation", 2, 100.0, 110.0, 300.0, "lpm")
BOUNDS = ((0.0, 300.0), (300.0, 600.0), (600.0, 900.0), (900.0, 1200.0))


def step(t: float, alarm: bool = False) -> StreamStep:
    return StreamStep(t, "circulating", 1.0, math.nan, alarm, "", 0, math.nan, {"dq_hat": -t, "theta_a": 8.0})


class ScriptedSource:
    """A live source that hands out prepared updates, one per advance."""

    thresholds = (10.0, 5.0)

    def __init__(self, updates: list[LiveUpdate]) -> None:
        self.updates = list(updates)
        self.calls: list[tuple[float, int]] = []

    @property
    def done(self) -> bool:
        return not self.updates

    def advance(self, log_seconds: float, max_rows: int) -> LiveUpdate:
        self.calls.append((log_seconds, max_rows))
        return self.updates.pop(0) if self.updates else LiveUpdate()


def test_the_history_keeps_the_last_minutes_only():
    steps = tuple(step(float(t)) for t in range(0, 1000, 10))
    board = LiveBoard(ScriptedSource([LiveUpdate(steps[:50]), LiveUpdate(steps[50:])]), "demo", history_s=200)
    board.advance(500, 600)
    board.advance(500, 600)
    history = board.history()
    assert history["time_s"][0] == 790.0 and history["time_s"][-1] == 990.0
    assert list(history["dq_hat"]) == [-t for t in history["time_s"]]
    assert math.isnan(history["theta_b"][0])  # a column the steps lack is NaN, not an error
    assert board.rows == 100 and board.time_s == 990.0 and board.rig_state == "circulating"


def test_the_banner_shows_an_open_event_until_it_ends_and_is_acknowledged():
    later = Event("gas_influx", 3, 300.0, 301.0, 50.0, "lpm")
    updates = [
        LiveUpdate((step(101.0, True),), (EventChange("start", 1, LOSS, 101.0),)),
        LiveUpdate((step(200.0),), (EventChange("end", 1, LOSS, 200.0),)),
        LiveUpdate((step(301.0, True),), (EventChange("start", 2, later, 301.0),)),
    ]
    board = LiveBoard(ScriptedSource(updates), "demo")
    assert board.banner is None
    board.advance(1, 600)
    assert (board.banner.event_id, board.banner.open, board.banner.acknowledged) == (1, True, False)
    board.acknowledge()
    assert (board.banner.open, board.banner.acknowledged) == (True, True)
    board.advance(1, 600)
    assert board.banner is None  # ended and seen
    board.advance(1, 600)
    assert board.banner.event_id == 2 and not board.banner.acknowledged


def test_an_alarm_that_ended_unseen_stays_on_the_banner():
    updates = [
        LiveUpdate((step(101.0),), (EventChange("start", 1, LOSS, 101.0), EventChange("end", 1, LOSS, 150)))
    ]
    board = LiveBoard(ScriptedSource(updates), "demo")
    board.advance(1, 600)
    assert (board.banner.open, board.banner.acknowledged) == (False, False)
    children, css = banner_view(board.banner, board.time_s, BOUNDS)
    assert css == "live-banner live-banner-ended"
    text = " ".join(str(getattr(c, "children", "")) for c in children)
    assert "Alarm (ended)" in text and "ended 0:01:50" in text


def test_the_banner_says_type_position_magnitude_and_since_when():
    board = LiveBoard(
        ScriptedSource([LiveUpdate((step(160.0, True),), (EventChange("start", 1, LOSS, 160.0),))]), "x"
    )
    board.advance(1, 600)
    children, css = banner_view(board.banner, board.time_s, BOUNDS)
    text = [str(getattr(c, "children", "")) for c in children]
    assert css == "live-banner live-banner-alarm"
    assert text[0] == "ALARM" and "Lost circulation" in text
    assert "position 2 (300-600 m from the bit)" in text and "300 L/min" in text
    assert "since 0:01:40 (60 s)" in text
    assert banner_view(None, None, BOUNDS)[1] == "live-banner live-banner-none"


def test_the_status_line_counts_rows_and_events():
    board = LiveBoard(
        ScriptedSource([LiveUpdate((step(61.0),), (EventChange("start", 1, LOSS, 61.0),))]), "Demo"
    )
    assert status_text(board, 20, False) == "Demo: calibrated, starting"
    board.advance(1, 600)
    assert (
        status_text(board, 20, False) == "Demo: 0:01:01 of log time, 1 rows diagnosed, at 20×; 1 event so far"
    )
    assert "replayed to the end" in status_text(board, 20, True)


def test_the_rolling_figure_draws_each_row_the_thresholds_and_the_events():
    steps = tuple(step(float(t)) for t in range(100, 200))
    board = LiveBoard(ScriptedSource([LiveUpdate(steps)]), "demo")
    board.advance(100, 600)
    fig = live_figure(board.history(), (10.0, 5.0), [LOSS])
    thresholds = [tr for tr in fig.data if tr.name == "Threshold h"]
    assert [tuple(tr.y) for tr in thresholds] == [(10.0, 10.0), (5.0, 5.0)]
    assert [tr.x[0] * 60 for tr in thresholds] == [100.0, 100.0]  # from the oldest row shown, in minutes
    n = len(live_rows(board.history()))
    assert n == 5  # θ_b, θ_a, Δq̂, g_D, g_I
    assert fig.layout[f"yaxis{n}"].type == "log" and fig.layout[f"yaxis{n - 1}"].type == "log"
    assert fig.layout.yaxis.type != "log"
    (shade,) = fig.layout.shapes
    assert (shade.x0 * 60, shade.x1 * 60) == pytest.approx((100.0, 110.0))
    assert live_figure(LiveBoard(ScriptedSource([]), "x").history(), None, []).data  # empty: no error


def test_a_reduced_layout_draws_its_friction_group_as_the_review_does():
    """Surface sensors only: the stream estimates θ_dba (its members θ_d, θ_b, θ_a read the well's
    physics split, not the data); the Live view draws θ_dba and Δq̂, the review's rows less θ_d/θ_c."""
    surface = {"dq_hat": 0.0, "theta_d": 1.0, "theta_b": 2.0, "theta_a": 3.0, "theta_dba": 6.0}
    steps = tuple(
        StreamStep(float(t), "circulating", 1.0, math.nan, False, "", 0, math.nan, surface) for t in range(50)
    )
    board = LiveBoard(ScriptedSource([LiveUpdate(steps)]), "surface")
    board.advance(50, 600)
    history = board.history()
    keys = [key for key, _ in live_rows(history)]
    assert keys == ["theta_dba", "dq_hat", "g_detection", "g_localization"]
    fig = live_figure(history, (10.0, 5.0), [])
    assert fig.layout.annotations[0].text.startswith("Total friction θ_dba")
    assert list(fig.data[0].y) == [6.0] * 50


def test_the_choices_are_the_cases_and_an_uploaded_log(dash_app):
    engine = dash_app.engine
    assert live_choices(engine, None) == [{"label": "Lost circulation in segment 2", "value": "loss_demo"}]
    assert live_choices(engine, {"log": "loss_demo"}) == live_choices(engine, None)


def test_start_ticks_and_acknowledge_through_the_endpoint(call):
    started = call(LiveIds.SESSION, {f"{LiveIds.SOURCE}.value": "loss_demo"}, [f"{LiveIds.START}.n_clicks"])
    key = started[LiveIds.SESSION]["data"]["key"]
    assert started[LiveIds.TICK]["disabled"] is False
    session = {f"{LiveIds.SESSION}.data": {"key": key}, f"{LiveIds.SPEED}.value": 50}
    seen = None
    for ticks in range(1, 40):  # 50 s of log time a tick: the incident starts at 1200 s
        out = call(
            LiveIds.FIGURE, {**session, f"{LiveIds.TICK}.n_intervals": ticks}, [f"{LiveIds.TICK}.n_intervals"]
        )
        if out[LiveIds.BANNER]["className"].endswith("alarm"):
            seen = out
            break
    assert seen is not None, "no alarm banner by 1950 s of log time"
    assert "Lost circulation" in str(seen[LiveIds.BANNER]["children"])
    assert "circulating" in seen[LiveIds.RIG_STATE]["children"]
    # While the replay runs the click leaves the banner to the next tick (a tick computed before the
    # click could otherwise arrive after the click's answer and show the alarm again).
    assert call(f"{LiveIds.BANNER}.children@", session, [f"{LiveIds.ACKNOWLEDGE}.n_clicks"]) == {}
    after = call(
        LiveIds.FIGURE, {**session, f"{LiveIds.TICK}.n_intervals": ticks + 1}, [f"{LiveIds.TICK}.n_intervals"]
    )
    assert after[LiveIds.BANNER]["className"] == "live-banner live-banner-acknowledged"


def test_a_tick_of_an_unknown_session_stops_the_timer_with_a_message(call):
    values = {f"{LiveIds.SESSION}.data": {"key": "gone"}, f"{LiveIds.SPEED}.value": 1}
    out = call(LiveIds.FIGURE, {**values, f"{LiveIds.TICK}.n_intervals": 1}, [f"{LiveIds.TICK}.n_intervals"])
    assert out[LiveIds.TICK]["disabled"] is True
    assert "press Start again" in out[LiveIds.STATUS]["children"]


def test_a_tick_while_another_moves_the_board_changes_nothing(call, dash_app):
    started = call(LiveIds.SESSION, {f"{LiveIds.SOURCE}.value": "loss_demo"}, [f"{LiveIds.START}.n_clicks"])
    key = started[LiveIds.SESSION]["data"]["key"]
    board = dash_app.engine.live_session(key)
    values = {f"{LiveIds.SESSION}.data": {"key": key}, f"{LiveIds.SPEED}.value": 50}
    with board.lock:  # a slow tick still running
        out = call(
            LiveIds.FIGURE, {**values, f"{LiveIds.TICK}.n_intervals": 1}, [f"{LiveIds.TICK}.n_intervals"]
        )
    assert out == {} and board.rows == 0
    call(LiveIds.FIGURE, {**values, f"{LiveIds.TICK}.n_intervals": 2}, [f"{LiveIds.TICK}.n_intervals"])
    assert board.rows > 0


def test_the_rows_of_a_tick_follow_the_measured_speed():
    from drilldiag_app.views.live.board import FIRST_ROWS

    steps = tuple(step(float(t)) for t in range(200))
    source = ScriptedSource([LiveUpdate(steps[:100]), LiveUpdate(steps[100:])])
    board = LiveBoard(source, "demo")
    board.advance(50, 600)
    board.advance(50, 600)
    assert source.calls[0] == (50, FIRST_ROWS)
    assert 1 <= source.calls[1][1] <= 600  # what the measured speed allows, never above the cap
