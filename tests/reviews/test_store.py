"""The review store: idempotent recording, labels, inheritance across runs, the schema's versions, and
the false-alarm rate from labels."""

from __future__ import annotations

import math
from datetime import UTC, datetime, timedelta

import pytest
from sqlalchemy import create_engine, inspect, text

from drilldiag.errors import ConfigError, DrilldiagError
from drilldiag.pipeline.results import Event
from drilldiag.reviews import DiagnosisRecord, ReviewStore, false_alarm_rate
from drilldiag.reviews.inheritance import ReviewedEvent, label_source, overlap_s
from drilldiag.reviews.migrations import MIGRATIONS, SCHEMA_VERSION, current_version, migrate

WASHOUT = Event("washout", 2, 100.0, 200.0, 50.0, "lpm")
PACK_OFF = Event("pack_off", None, 300.0, 310.0, None, "bar")


def record(settings=None, events=(WASHOUT, PACK_OFF), log_hash="a" * 64, name="a.csv", duration_s=3600.0):
    return DiagnosisRecord(
        log_name=name,
        log_hash=log_hash,
        log_duration_s=duration_s,
        well_name="loop",
        well_file="<bundled loop.toml>",
        settings=settings or {"window_detection": 200},
        calibration_s=(0.0, 600.0),
        events=tuple(events),
    )


@pytest.fixture
def store(tmp_path) -> ReviewStore:
    return ReviewStore(f"sqlite:///{tmp_path / 'reviews.sqlite'}")


def test_recording_the_same_diagnosis_twice_keeps_one_run_and_its_events(store):
    first, second = store.record(record()), store.record(record())
    assert first == second
    events = store.events()
    assert [(e.type, e.position, e.start_s, e.end_s, e.magnitude, e.magnitude_unit) for e in events] == [
        ("washout", 2, 100.0, 200.0, 50.0, "lpm"),
        ("pack_off", None, 300.0, 310.0, None, "bar"),
    ]
    assert [e.event_index for e in events] == [0, 1]
    assert {e.log for e in events} == {"a.csv"} and all(e.label is None for e in events)


def test_other_settings_other_log_content_or_name_are_other_runs(store):
    runs = {
        store.record(record()),
        store.record(record(settings={"window_detection": 300})),
        store.record(record(log_hash="b" * 64)),
        store.record(record(name="b.csv")),
    }
    assert len(runs) == 4 and len(store.events()) == 8


def test_a_label_is_kept_with_note_who_and_when_and_replaces_the_earlier_one(store):
    run = store.record(record())
    event = store.events(run)[0]
    at = datetime(2026, 12, 18, 5, 0, tzinfo=UTC)
    store.label(event.id, "unsure", note="first look", by="ana", at=at)
    labelled = store.label(
        event.id, "confirmed", note="seen on the rig", by="ben", at=at + timedelta(hours=1)
    )
    assert (labelled.label, labelled.note, labelled.by, labelled.at) == (
        "confirmed",
        "seen on the rig",
        "ben",
        at + timedelta(hours=1),
    )
    assert not labelled.inherited
    assert store.reviews_for(record()) == [
        {
            "event_index": 0,
            "label": "confirmed",
            "note": "seen on the rig",
            "by": "ben",
            "at": "2026-12-18T06:00:00+00:00",
            "inherited": False,
        }
    ]


def test_unknown_event_and_unknown_label_are_errors_naming_them(store):
    store.record(record())
    with pytest.raises(DrilldiagError, match="no event with id 99"):
        store.label(99, "confirmed")
    with pytest.raises(ConfigError, match="'maybe'"):
        store.label(1, "maybe")


def test_reviews_of_a_diagnosis_never_recorded_are_empty(store):
    assert store.reviews_for(record(log_hash="c" * 64)) == []


def test_a_run_with_other_settings_inherits_the_label_of_an_overlapping_reviewed_event(store):
    first = store.record(record())
    washout = store.events(first)[0]
    store.label(washout.id, "false_alarm", note="pump trip", by="ana")
    overlapping = Event("washout", 3, 150.0, 260.0, 40.0, "lpm")
    apart = Event("washout", 3, 400.0, 450.0, 40.0, "lpm")
    other_type = Event("lost_circulation", 1, 120.0, 180.0, 30.0, "lpm")
    second = store.record(record(settings={"window_detection": 300}, events=(overlapping, apart, other_type)))
    inherited, not_overlapping, not_same_type = store.events(second)
    assert (inherited.label, inherited.note, inherited.by, inherited.inherited) == (
        "false_alarm",
        "pump trip",
        "ana",
        True,
    )
    assert not_overlapping.label is None and not_same_type.label is None
    # An inherited label is not passed on again; a person's label replaces it and is no longer inherited.
    third = store.record(record(settings={"window_detection": 400}, events=(overlapping,)))
    assert store.events(third)[0].label == "false_alarm"
    relabelled = store.label(inherited.id, "confirmed", by="ben")
    assert relabelled.label == "confirmed" and not relabelled.inherited


def test_a_label_given_later_passes_at_once_to_the_other_runs_of_the_log(store):
    first = store.record(record())
    later = store.record(record(settings={"window_detection": 300}))
    other_log = store.record(record(log_hash="b" * 64))
    store.label(store.events(later)[0].id, "confirmed", by="ana")
    taken = store.events(first)[0]
    assert (taken.label, taken.inherited, taken.by) == ("confirmed", True, "ana")
    assert store.events(first)[1].label is None  # the pack-off does not overlap the washout
    assert all(e.label is None for e in store.events(other_log))
    assert store.record(record()) == first and len(store.events()) == 6


def test_inheritance_takes_the_longest_overlap_then_the_latest_review():
    t0 = datetime(2026, 1, 1, tzinfo=UTC)
    short = ReviewedEvent(1, "washout", 0.0, 110.0, t0)
    long = ReviewedEvent(2, "washout", 150.0, 400.0, t0)
    assert label_source("washout", 100.0, 300.0, [short, long]) == long
    same, newer = (
        ReviewedEvent(3, "washout", 100.0, 300.0, t0),
        ReviewedEvent(4, "washout", 100.0, 300.0, t0 + timedelta(1)),
    )
    assert label_source("washout", 100.0, 300.0, [newer, same]) == newer
    assert label_source("washout", 500.0, 600.0, [short, long]) is None
    assert label_source("gas_influx", 100.0, 300.0, [short, long]) is None
    # Closed intervals: an instant event at a reviewed event's end still overlaps it.
    assert label_source("washout", 110.0, 110.0, [short]) == short
    assert overlap_s(0, 10, 5, 20) == 5 and overlap_s(0, 10, 20, 30) == 0


def test_an_empty_database_is_brought_to_the_current_schema_version(tmp_path):
    url = f"sqlite:///{tmp_path / 'fresh.sqlite'}"
    ReviewStore(url).events()
    engine = create_engine(url)
    with engine.connect() as conn:
        assert current_version(conn) == SCHEMA_VERSION == len(MIGRATIONS)
        assert {"schema_version", "logs", "runs", "events", "reviews"} <= set(inspect(conn).get_table_names())
        assert conn.execute(text("PRAGMA journal_mode")).scalar() == "wal"


def test_migration_runs_only_the_steps_after_the_database_version_and_refuses_a_newer_one(tmp_path):
    url = f"sqlite:///{tmp_path / 'old.sqlite'}"
    store = ReviewStore(url)
    store.record(record())  # a database at the current version, with data
    applied = []

    def next_step(conn):
        applied.append(current_version(conn))
        conn.execute(text("ALTER TABLE reviews ADD COLUMN shift TEXT"))

    engine = create_engine(url)
    with engine.begin() as conn:
        assert migrate(conn, url, (*MIGRATIONS, next_step)) == SCHEMA_VERSION + 1
    with engine.begin() as conn:
        assert migrate(conn, url, (*MIGRATIONS, next_step)) == SCHEMA_VERSION + 1  # nothing to do
    assert applied == [SCHEMA_VERSION]
    with pytest.raises(DrilldiagError, match="newer than this drilldiag"):
        ReviewStore(url).events()
    assert len(store.events()) == 2  # an already-open store keeps working


def test_a_malformed_url_is_an_error_naming_it():
    with pytest.raises(ConfigError, match="--db nosuchdriver://x"):
        ReviewStore("nosuchdriver://x").events()


def test_false_alarm_rate_counts_labelled_events_over_the_log_time_of_reviewed_runs(store):
    one = store.record(record(duration_s=7200.0))
    two = store.record(record(log_hash="b" * 64, duration_s=3600.0))
    store.record(record(log_hash="c" * 64, duration_s=36000.0))  # never reviewed: its time does not count
    a, b = store.events(one)
    c, _ = store.events(two)
    store.label(a.id, "false_alarm", by="x")
    store.label(b.id, "confirmed", by="x")
    store.label(c.id, "false_alarm", by="x")
    rate = false_alarm_rate(store.events())
    assert (rate.false_alarms, rate.labelled, rate.reviewed_hours) == (2, 3, 3.0)
    assert rate.per_hour == pytest.approx(2 / 3) and rate.share == pytest.approx(2 / 3)
    nothing = false_alarm_rate([])
    assert math.isnan(nothing.per_hour) and math.isnan(nothing.share)
