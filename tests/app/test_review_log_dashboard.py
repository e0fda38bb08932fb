"""The review log in the dashboard: every run recorded, the label and note of an event row saved with
who (HTTP Basic user, else the OS user), the History view's filters, rate and CSV export; and the pure
functions behind them."""

from __future__ import annotations

import base64
import csv
import io
import json
from datetime import UTC, datetime

import pytest
from drilldiag_app import create_app
from drilldiag_app.views.history.filters import (
    UNLABELLED,
    choices,
    counted,
    csv_text,
    rate_text,
    select_events,
)
from drilldiag_app.views.review.labelling import review_status

from drilldiag.pipeline.settings import DiagnoserSettings
from drilldiag.reviews import EventReview, FalseAlarmRate
from drilldiag.reviews.store import os_user_name


@pytest.fixture
def dash_app(sample_dir, tmp_path, fake_core):
    """The dashboard on its own review database (the shared fixture's would be the run-wide default)."""
    return create_app(
        sample_dir, tmp_path / "cache", core=fake_core, db_url=f"sqlite:///{tmp_path / 'r.sqlite'}"
    )


@pytest.fixture
def run_data(dash_app):
    key = dash_app.engine.run("loss_demo", (0.0, 600.0), DiagnoserSettings())
    return {"key": key, "log": "loss_demo"}


def _save(dash_app, run_data, index, label, note, changed="label", user=None) -> tuple[int, str]:
    """POST the MATCH callback of event row ``index`` as the browser does; returns (status, text shown)."""
    (cb,) = [c for c in dash_app._callback_list if "event-review-status" in c["output"]]

    def pid(kind):
        return {"index": index, "type": kind}

    body = {
        "output": cb["output"],
        "outputs": {"id": pid("event-review-status"), "property": "children"},
        "inputs": [
            {"id": pid("event-label"), "property": "value", "value": label},
            {"id": pid("event-note"), "property": "value", "value": note},
        ],
        "state": [{"id": "run", "property": "data", "value": run_data}],
        "changedPropIds": [
            json.dumps(pid(f"event-{changed}"), separators=(",", ":"), sort_keys=True) + ".value"
        ],
    }
    headers = {}
    if user:
        headers["Authorization"] = "Basic " + base64.b64encode(f"{user}:secret".encode()).decode()
    response = dash_app.server.test_client().post("/_dash-update-component", json=body, headers=headers)
    if response.status_code != 200:
        return response.status_code, ""
    (shown,) = json.loads(response.get_data(as_text=True))["response"].values()
    return 200, shown["children"]


def test_every_dashboard_run_is_recorded_once(dash_app, run_data):
    engine = dash_app.engine
    recorded = engine.reviews.events()
    assert len(recorded) == len(engine.result(run_data["key"]).diagnosis.events) > 0
    engine.run("loss_demo", (0.0, 600.0), DiagnoserSettings())  # served from the cache: no duplicate
    assert len(engine.reviews.events()) == len(recorded)
    assert {e.log for e in recorded} == {"loss_demo.csv"}


def test_a_label_and_note_are_saved_with_the_http_user_and_shown_in_the_table_again(dash_app, run_data, call):
    status, text = _save(dash_app, run_data, 0, "false_alarm", "pump trip", user="ana")
    assert status == 200 and text.startswith("Saved: ana,")
    (review,) = [e for e in dash_app.engine.event_reviews(run_data["key"]) if e.label]
    assert (review.event_index, review.label, review.note, review.by) == (
        0,
        "false_alarm",
        "pump trip",
        "ana",
    )
    out = call("events-table", {"run.data": run_data}, ["run.data"])
    table = json.dumps(out["events-table"]["children"])
    assert '"value": "false_alarm"' in table and '"value": "pump trip"' in table and "Saved: ana" in table


def test_without_credentials_the_reviewer_is_the_os_user_and_a_note_waits_for_a_label(dash_app, run_data):
    assert _save(dash_app, run_data, 0, None, "look again", changed="note") == (
        200,
        "Choose a label to save the note.",
    )
    assert not [e for e in dash_app.engine.reviews.events() if e.label]
    status, text = _save(dash_app, run_data, 0, "unsure", "look again", changed="note")
    assert status == 200 and text.startswith(f"Saved: {os_user_name()},")


def test_history_filters_rate_and_export(dash_app, run_data, call):
    _save(dash_app, run_data, 0, "false_alarm", "", user="ana")
    n = len(dash_app.engine.reviews.events())
    everything = call("history-table", {"tabs.value": "history"}, ["tabs.value"])
    assert f"{counted(n, 'event')} of 1 log." in everything["history-count"]["children"]
    assert everything["history-well"]["options"] == [
        {"label": "IRIS 1400 m horizontal flow loop", "value": "IRIS 1400 m horizontal flow loop"}
    ]
    rate = everything["history-rate"]["children"]
    assert (
        "1 false alarm in 0.7 h" in rate
        and "100 % of labelled events are false alarms (1 labelled event)" in rate
    )
    only_unlabelled = call(
        "history-table",
        {"tabs.value": "history", "history-label.value": [UNLABELLED]},
        ["history-label.value"],
    )
    assert f"{counted(n - 1, 'event')} of" in only_unlabelled["history-count"]["children"]
    out = call(
        "history-download",
        {"history-export.n_clicks": 1, "history-label.value": ["false_alarm"]},
        ["history-export.n_clicks"],
    )
    download = out["history-download"]["data"]
    rows = list(csv.DictReader(io.StringIO(download["content"])))
    assert download["filename"] == "drilldiag_reviews.csv"
    assert [(r["label"], r["by"], r["event_index"]) for r in rows] == [("false_alarm", "ana", "0")]
    assert call("history-table", {"tabs.value": "review"}, ["tabs.value"]) == {}


def _event(id_, well="w1", type_="washout", label=None, day=1, run_id=1, duration_s=3600.0) -> EventReview:
    return EventReview(
        id=id_,
        run_id=run_id,
        event_index=0,
        log="a.csv",
        log_hash="h",
        log_duration_s=duration_s,
        well=well,
        recorded_at=datetime(2026, 12, day, 12, tzinfo=UTC),
        type=type_,
        position=1,
        start_s=10.0,
        end_s=20.0,
        magnitude=5.0,
        magnitude_unit="lpm",
        label=label,
        note="",
        inherited=False,
        by="ana" if label else None,
        at=datetime(2026, 12, day, 13, tzinfo=UTC) if label else None,
    )


def test_select_events_by_well_type_label_and_recorded_date():
    events = [
        _event(1),
        _event(2, well="w2", label="confirmed", day=5),
        _event(3, type_="gas_influx", label="false_alarm", day=9),
    ]
    ids = lambda chosen: [e.id for e in chosen]  # noqa: E731
    assert ids(select_events(events)) == [1, 2, 3]
    assert ids(select_events(events, wells=["w1"])) == [1, 3]
    assert ids(select_events(events, types=["washout"])) == [1, 2]
    assert ids(select_events(events, labels=[UNLABELLED, "false_alarm"])) == [1, 3]
    assert ids(select_events(events, start_date="2026-12-05", end_date="2026-12-09")) == [2, 3]
    assert ids(select_events(events, end_date="2026-12-05T00:00:00")) == [1, 2]
    assert choices(events) == (["w1", "w2"], ["gas_influx", "washout"])


def test_rate_text_and_review_status_say_what_was_measured_and_who_labelled():
    assert "no labelled events" in rate_text(FalseAlarmRate(0, 0, 0.0))
    assert rate_text(FalseAlarmRate(3, 12, 6.0)) == (
        "False-alarm rate from the labels: 0.50 per hour of reviewed log time (3 false alarms in 6.0 h); "
        "25 % of labelled events are false alarms (12 labelled events)."
    )
    labelled = _event(1, label="confirmed")
    assert review_status(labelled) == "Saved: ana, 2026-12-01 13:00 UTC"
    assert review_status(_event(1)) == "" and review_status(None) == ""
    inherited = EventReview(**{**labelled.__dict__, "inherited": True})
    assert review_status(inherited).startswith("Inherited from a run with other settings (ana")


def test_csv_export_has_every_field_once_per_event():
    rows = list(csv.DictReader(io.StringIO(csv_text([_event(1), _event(2, label="confirmed")]))))
    assert [r["id"] for r in rows] == ["1", "2"]
    assert {"id", "log", "well", "type", "start_s", "label", "note", "by", "at", "inherited"} <= set(rows[0])
    assert rows[1]["label"] == "confirmed" and rows[0]["label"] == ""


def test_the_engine_gives_a_runs_reviews_for_its_report(dash_app, run_data):
    engine = dash_app.engine
    assert engine.reviews_for(run_data["key"]) == []
    _save(dash_app, run_data, 0, "confirmed", "seen", user="ana")
    (review,) = engine.reviews_for(run_data["key"])
    assert {k: review[k] for k in ("event_index", "label", "note", "by", "inherited")} == {
        "event_index": 0,
        "label": "confirmed",
        "note": "seen",
        "by": "ana",
        "inherited": False,
    }
    assert review["at"].endswith("+00:00")
