"""Pure pieces of the History view: the filters over recorded events, their choices, the false-alarm
read-out and the CSV export."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Sequence
from datetime import date

from drilldiag.reviews import EventReview, FalseAlarmRate

#: The label filter's value for events nobody has labelled (yet).
UNLABELLED = "unlabelled"


def select_events(
    events: Iterable[EventReview],
    wells: Sequence[str] | None = None,
    types: Sequence[str] | None = None,
    labels: Sequence[str] | None = None,
    start_date: str | None = None,
    end_date: str | None = None,
) -> list[EventReview]:
    """The events of the chosen wells, types and labels (empty or None: all), recorded between the two
    dates (ISO ``YYYY-MM-DD``, UTC, both included)."""
    first = date.fromisoformat(start_date[:10]) if start_date else date.min
    last = date.fromisoformat(end_date[:10]) if end_date else date.max
    return [
        e
        for e in events
        if (not wells or e.well in wells)
        and (not types or e.type in types)
        and (not labels or (e.label or UNLABELLED) in labels)
        and first <= e.recorded_at.date() <= last
    ]


def choices(events: Iterable[EventReview]) -> tuple[list[str], list[str]]:
    """The wells and the incident types that occur among the recorded events, sorted."""
    events = list(events)
    return sorted({e.well for e in events}), sorted({e.type for e in events})


def counted(n: int, thing: str) -> str:
    """ "1 event", "2 events"."""
    return f"{n} {thing}{'s' * (n != 1)}"


def rate_text(rate: FalseAlarmRate) -> str:
    """The false-alarm rate as the view states it."""
    if not rate.labelled:
        return "False-alarm rate: no labelled events among these yet."
    per_hour = f"{rate.per_hour:.2f} per hour" if not math.isnan(rate.per_hour) else "no reviewed log time"
    return (
        f"False-alarm rate from the labels: {per_hour} of reviewed log time "
        f"({counted(rate.false_alarms, 'false alarm')} in {rate.reviewed_hours:.1f} h); "
        f"{100 * rate.share:.0f} % of labelled events are false alarms "
        f"({counted(rate.labelled, 'labelled event')})."
    )


CSV_COLUMNS = tuple(EventReview.__dataclass_fields__)


def csv_text(events: Iterable[EventReview]) -> str:
    """The events as CSV, one row each, every field of :class:`~drilldiag.reviews.EventReview`."""
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=CSV_COLUMNS, lineterminator="\n")
    writer.writeheader()
    for e in events:
        writer.writerow(e.to_dict())
    return out.getvalue()
