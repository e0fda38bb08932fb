"""What a report is built from: the log and its identity, the well, the calibration, the diagnosis, and the
reviews (optional: the review log is another part of the dashboard, and hands them over as plain dicts)."""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any

from drilldiag.errors import DrilldiagError
from drilldiag.logs.log import Log
from drilldiag.pipeline.results import Diagnosis
from drilldiag.well import WellConfig


def now_utc() -> str:
    """The report's time stamp: minutes, UTC."""
    return datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")


def content_sha256(data: bytes) -> str:
    """The log's identity: SHA-256 of its bytes as read (a renamed copy has the same identity)."""
    return hashlib.sha256(data).hexdigest()


@dataclass(frozen=True)
class Review:
    """An operator's verdict on one event (index into the diagnosis's events)."""

    event: int
    label: str
    note: str = ""
    by: str = ""
    at: str = ""
    inherited: bool = False


def reviews_from_dicts(reviews: Iterable[dict] | None, n_events: int) -> tuple[Review, ...]:
    """Reviews as the review log gives them (``Engine.reviews_for``): {"event_index", "label", "note", "by",
    "at"} (``inherited`` optional); an index
    outside the events or a missing label is an error naming the review, not a silently dropped verdict."""
    out = []
    for i, r in enumerate(reviews or ()):
        event, label = r.get("event_index"), r.get("label")
        if not isinstance(event, int) or isinstance(event, bool) or not 0 <= event < n_events:
            raise DrilldiagError(
                f"review {i}: 'event_index' must be an event index 0..{n_events - 1}, got {event!r}"
            )
        if not isinstance(label, str) or not label:
            raise DrilldiagError(f"review {i} (event {event}): 'label' must be a word, got {label!r}")
        out.append(
            Review(
                event,
                label,
                str(r.get("note") or ""),
                str(r.get("by") or ""),
                str(r.get("at") or ""),
                bool(r.get("inherited", False)),
            )
        )
    return tuple(out)


@dataclass(frozen=True)
class ReportInput:
    """Everything one report shows.

    ``calibration`` is the run's drilldiag.pipeline.calibration.Calibration (the report reads its
    interval, n_h0_samples, weibull, thresholds, h0_band, settings and notices). ``generated_at`` is
    the time stamp printed in the header (UTC; now by default).
    """

    log: Log
    log_name: str
    log_sha256: str
    well: WellConfig
    calibration: Any
    diagnosis: Diagnosis
    reviews: tuple[Review, ...] = ()
    generated_at: str = field(default_factory=now_utc)

    def review_of(self, event: int) -> Review | None:
        """The latest review of an event (the list is in the order they were made), None if none."""
        found = [r for r in self.reviews if r.event == event]
        return found[-1] if found else None
