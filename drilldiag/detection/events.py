"""From per-sample alarms to events: maximal alarm stretches with type, position and magnitude.

Rules (documented for operators):

* An event is a maximal stretch of samples where the detection statistic exceeds its threshold while
  monitoring is on (DESIGN §3.3). Two stretches separated by less than ``merge_gap_s`` are one event
  (a statistic that dips under its threshold for a second does not end an incident).
* The event's type is the type isolated most often over its samples; its position is the position
  located most often among samples where localization succeeded (null where it never did, or for types
  without a position); its magnitude is the median of the per-sample magnitude estimates of that type.
* start_s is the first alarm sample, end_s the last.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np

from drilldiag.pipeline.results import Event

MAGNITUDE_UNITS = {
    "lost_circulation": "lpm",
    "gas_influx": "lpm",
    "washout": "lpm",
    "bit_plugging": "fraction",
    "pack_off": "bar",
}


@dataclass(frozen=True)
class EventRules:
    merge_gap_s: float = 5.0


def alarm_stretches(alarm: np.ndarray, time_s: np.ndarray, merge_gap_s: float) -> list[tuple[int, int]]:
    """[first, last] sample indices of each maximal alarm stretch, gaps shorter than merge_gap_s merged."""
    idx = np.flatnonzero(alarm)
    if idx.size == 0:
        return []
    stretches = []
    start = prev = int(idx[0])
    for i in idx[1:]:
        i = int(i)
        if i > prev + 1 and time_s[i] - time_s[prev] > merge_gap_s:
            stretches.append((start, prev))
            start = i
        prev = i
    stretches.append((start, prev))
    return stretches


def build_events(
    alarm: np.ndarray,
    time_s: np.ndarray,
    isolated_type: np.ndarray,
    position: np.ndarray,
    magnitude: np.ndarray,
    rules: EventRules,
) -> tuple[Event, ...]:
    """Events from per-sample arrays (isolated_type "" and position 0 mean none; magnitude NaN unknown)."""
    events = []
    for first, last in alarm_stretches(alarm, time_s, rules.merge_gap_s):
        span = slice(first, last + 1)
        on = alarm[span]
        types = [t for t in isolated_type[span][on] if t]
        if not types:
            continue
        kind = Counter(types).most_common(1)[0][0]
        same = on & (isolated_type[span] == kind)
        located = [int(p) for p in position[span][same] if p > 0]
        where = Counter(located).most_common(1)[0][0] if located else None
        mags = magnitude[span][same]
        mags = mags[np.isfinite(mags)]
        events.append(
            Event(
                type=kind,
                position=where,
                start_s=float(time_s[first]),
                end_s=float(time_s[last]),
                magnitude=float(np.median(mags)) if mags.size else None,
                magnitude_unit=MAGNITUDE_UNITS[kind],
            )
        )
    return tuple(events)
