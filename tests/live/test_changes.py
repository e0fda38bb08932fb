"""Event changes: start once, update on a material change, end once no alarm can join the event."""

from __future__ import annotations

from drilldiag.detection.events import Event
from drilldiag.live.changes import UPDATE_MAGNITUDE_SHARE, EventTracker, changed

GAP = 30.0


def loss(start: float, end: float, magnitude: float | None = 300.0, position: int | None = 1) -> Event:
    return Event("lost_circulation", position, start, end, magnitude, "lpm")


def kinds(changes) -> list[tuple[str, int]]:
    return [(c.kind, c.id) for c in changes]


def test_an_event_starts_updates_and_ends_once():
    tracker = EventTracker(GAP)
    assert kinds(tracker.changes((loss(100, 101),), 101)) == [("start", 1)]
    assert tracker.changes((loss(100, 110, 310.0),), 110) == []  # 3 %: not material
    assert kinds(tracker.changes((loss(100, 120, 400.0),), 120)) == [("update", 1)]
    assert tracker.changes((loss(100, 130, 400.0),), 130 + GAP) == []  # exactly the gap: may still join
    (end,) = tracker.changes((loss(100, 130, 400.0),), 130 + GAP + 0.1)
    assert (end.kind, end.id, end.event.end_s, end.at_s) == ("end", 1, 130, 130 + GAP + 0.1)
    assert tracker.changes((loss(100, 130, 400.0),), 500) == []
    assert tracker.open_ids == ()


def test_ids_follow_the_order_of_start_and_a_new_event_gets_the_next():
    tracker = EventTracker(GAP, first_id=7)
    first = loss(100, 105)
    assert kinds(tracker.changes((first,), 105)) == [("start", 7)]
    second = loss(200, 201)
    assert kinds(tracker.changes((first, second), 201)) == [("end", 7), ("start", 8)]
    assert tracker.next_id == 9


def test_an_event_first_seen_long_after_its_end_starts_and_ends_at_once():
    (start, end) = EventTracker(GAP).changes((loss(100, 130),), 400)
    assert (start.kind, end.kind, start.id, end.id) == ("start", "end", 1, 1)


def test_finish_ends_every_open_event_as_it_stands():
    tracker = EventTracker(GAP)
    tracker.changes((loss(100, 101),), 101)
    finished = tracker.finish((loss(100, 150, None),), 150)
    assert kinds(finished) == [("update", 1), ("end", 1)]
    assert finished[-1].event.magnitude is None


def test_what_counts_as_a_change():
    base = loss(0, 1, 100.0)
    assert changed(base, loss(0, 1, 100.0 * (1 + UPDATE_MAGNITUDE_SHARE) + 1e-6))
    assert not changed(base, loss(0, 50, 100.0 * (1 + 0.9 * UPDATE_MAGNITUDE_SHARE)))
    assert changed(base, loss(0, 1, 100.0, position=2))
    assert changed(base, Event("gas_influx", 1, 0, 1, 100.0, "lpm"))
    assert changed(base, loss(0, 1, None)) and changed(loss(0, 1, None), base)
    assert not changed(loss(0, 1, None), loss(0, 9, None))


def test_the_json_line_holds_the_contract_fields():
    (start,) = EventTracker(GAP).changes((loss(100, 101),), 101)
    assert start.to_dict() == {
        "kind": "start",
        "id": 1,
        "type": "lost_circulation",
        "position": 1,
        "start_s": 100,
        "end_s": 101,
        "magnitude": 300.0,
        "magnitude_unit": "lpm",
        "at_s": 101.0,
    }
