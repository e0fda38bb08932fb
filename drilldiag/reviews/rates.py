"""The false-alarm rate measured from the operators' labels (the evaluation's rate, eq. 25 and
drilldiag.evaluation.metrics, comes from simulations with known truth; this one from real reviews)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from drilldiag.reviews.store import EventReview

SECONDS_PER_HOUR = 3600.0


@dataclass(frozen=True)
class FalseAlarmRate:
    """``false_alarms`` among ``labelled`` events over ``reviewed_hours`` of log time.

    Reviewed log time: the duration of each run with at least one labelled event, each run counted once
    (a log diagnosed with two settings and reviewed under both counts twice, as do its false alarms).
    ``per_hour`` and ``share`` are NaN where nothing was reviewed."""

    false_alarms: int
    labelled: int
    reviewed_hours: float

    @property
    def per_hour(self) -> float:
        return self.false_alarms / self.reviewed_hours if self.reviewed_hours > 0 else math.nan

    @property
    def share(self) -> float:
        return self.false_alarms / self.labelled if self.labelled else math.nan


def false_alarm_rate(events: Sequence[EventReview]) -> FalseAlarmRate:
    """The rate over ``events`` (labels given or inherited alike; unlabelled events do not count)."""
    labelled = [e for e in events if e.label is not None]
    durations = {e.run_id: e.log_duration_s for e in labelled}
    return FalseAlarmRate(
        false_alarms=sum(e.label == "false_alarm" for e in labelled),
        labelled=len(labelled),
        reviewed_hours=sum(durations.values()) / SECONDS_PER_HOUR,
    )
