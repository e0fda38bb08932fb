"""Label inheritance: a run with other settings keeps the operators' reviews of the same log.

An event of a new run inherits the label of a reviewed event of another run on the same log when both are
of the same type and overlap in time; among several, the one with the longest overlap, then the latest
review. Only labels given by a person are passed on (an inherited label is not inherited again).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime


@dataclass(frozen=True)
class ReviewedEvent:
    """A person's review of an event of another run of the same log."""

    event_id: int
    type: str
    start_s: float
    end_s: float
    reviewed_at: datetime


def overlap_s(a_start: float, a_end: float, b_start: float, b_end: float) -> float:
    """Length of the common time of [a_start, a_end] and [b_start, b_end] (0 when apart)."""
    return max(0.0, min(a_end, b_end) - max(a_start, b_start))


def _overlaps(a_start: float, a_end: float, b_start: float, b_end: float) -> bool:
    # Closed intervals: an event of one sample (start == end) inside another still overlaps it.
    return a_start <= b_end and b_start <= a_end


def label_source(
    type_: str, start_s: float, end_s: float, reviewed: Sequence[ReviewedEvent]
) -> ReviewedEvent | None:
    """The reviewed event that an event of ``type_`` over [start_s, end_s] takes its label from, or None."""
    candidates = [r for r in reviewed if r.type == type_ and _overlaps(start_s, end_s, r.start_s, r.end_s)]
    if not candidates:
        return None
    return max(candidates, key=lambda r: (overlap_s(start_s, end_s, r.start_s, r.end_s), r.reviewed_at))
