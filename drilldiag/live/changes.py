"""From successive event lists to the changes a monitor reports: an event starts, changes, ends.

The streaming diagnosis rebuilds its event list with the batch rules after every batch of samples
(:attr:`drilldiag.pipeline.stream.DiagnosisStream.events`). :class:`EventTracker` compares each list with
what it reported before and says, per event:

* ``start`` the first time the event is in the list (its start time never moves afterwards: an event is
  confirmed at its first unbroken second of alarm and starts at its first alarm sample);
* ``update`` when its type or position changes, or its magnitude moves by more than
  :data:`UPDATE_MAGNITUDE_SHARE` of the magnitude last reported (its end time grows with every alarm
  sample and is carried by every change, not a change of its own);
* ``end`` once the log has gone ``merge_gap_s`` past its last alarm sample without a new one: no later
  alarm can join it (:func:`drilldiag.detection.events.alarm_stretches`), so its fields are final, those
  of the batch diagnosis.

Events are keyed by their start time; ids count from ``first_id`` in order of start.
"""

from __future__ import annotations

from dataclasses import dataclass

from drilldiag.detection.events import Event

#: Share of the last reported magnitude by which the running median must move to be reported again.
UPDATE_MAGNITUDE_SHARE = 0.1
CHANGE_KINDS = ("start", "update", "end")


@dataclass(frozen=True)
class EventChange:
    """One reported change: ``kind`` (start, update, end), the event's ``id``, the event as it now stands,
    and ``at_s``, the log time of the row whose arrival showed the change."""

    kind: str
    id: int
    event: Event
    at_s: float

    def to_dict(self) -> dict:
        """The monitor's JSON line: kind, id, the event fields of docs/contracts.md §3, at_s."""
        return {"kind": self.kind, "id": self.id, **self.event.to_dict(), "at_s": self.at_s}


def changed(before: Event, now: Event) -> bool:
    """Whether ``now`` differs from the last reported ``before`` enough to report it."""
    if (before.type, before.position) != (now.type, now.position):
        return True
    if (before.magnitude is None) != (now.magnitude is None):
        return True
    if before.magnitude is None or now.magnitude is None:
        return False
    return abs(now.magnitude - before.magnitude) > UPDATE_MAGNITUDE_SHARE * abs(before.magnitude)


class EventTracker:
    """Remembers what was reported of each event; :meth:`changes` gives what is new."""

    def __init__(self, merge_gap_s: float, first_id: int = 1) -> None:
        self.merge_gap_s = merge_gap_s
        self.next_id = first_id
        self._ids: dict[float, int] = {}
        self._reported: dict[int, Event] = {}
        self._open: set[int] = set()

    @property
    def open_ids(self) -> tuple[int, ...]:
        return tuple(sorted(self._open))

    def changes(self, events: tuple[Event, ...], now_s: float) -> list[EventChange]:
        """What changed in ``events`` (the full list so far) with the log at ``now_s``."""
        out = []
        for event in events:
            event_id = self._ids.get(event.start_s)
            if event_id is None:
                event_id = self._ids[event.start_s] = self.next_id
                self.next_id += 1
                self._open.add(event_id)
                out.append(self._report("start", event_id, event, now_s))
            elif event_id not in self._open:
                continue
            elif changed(self._reported[event_id], event):
                out.append(self._report("update", event_id, event, now_s))
            if now_s - event.end_s > self.merge_gap_s:
                self._open.discard(event_id)
                out.append(self._report("end", event_id, event, now_s))
        return out

    def finish(self, events: tuple[Event, ...], now_s: float) -> list[EventChange]:
        """The log is over: every open event ends as it stands (first its last changes, if any)."""
        out = self.changes(events, now_s)
        for event in events:
            event_id = self._ids[event.start_s]
            if event_id in self._open:
                self._open.discard(event_id)
                out.append(self._report("end", event_id, event, now_s))
        return out

    def _report(self, kind: str, event_id: int, event: Event, now_s: float) -> EventChange:
        self._reported[event_id] = event
        return EventChange(kind, event_id, event, float(now_s))
