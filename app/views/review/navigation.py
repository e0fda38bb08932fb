"""Where the review plots look: zoom events told from the graph's autosize, and an event's window."""

from __future__ import annotations

import re

from drilldiag.pipeline.results import Event

from ...figures.common import SECONDS_PER_MINUTE

#: A relayout that carries no zoom (the graph's delayed autosize, legend clicks, selections).
NO_ZOOM = object()
_RANGE_KEY = re.compile(r"^xaxis\d*\.range\[(0|1)\]$")
_AUTORANGE_KEY = re.compile(r"^xaxis\d*\.autorange$")


def range_from_relayout(relayout: dict | None):
    """Time range in seconds from a graph's relayoutData, None for "whole log", NO_ZOOM otherwise."""
    if not relayout:
        return NO_ZOOM
    if any(_AUTORANGE_KEY.match(k) and v for k, v in relayout.items()):
        return None
    bounds = {int(m.group(1)): v for k, v in relayout.items() if (m := _RANGE_KEY.match(k))}
    for key, value in relayout.items():
        if re.match(r"^xaxis\d*\.range$", key) and isinstance(value, list | tuple) and len(value) == 2:
            bounds = {0: value[0], 1: value[1]}
    if set(bounds) != {0, 1}:
        return NO_ZOOM
    return (float(bounds[0]) * SECONDS_PER_MINUTE, float(bounds[1]) * SECONDS_PER_MINUTE)


def event_window(event: Event, log_span_s: tuple[float, float]) -> tuple[float, float]:
    """The time range that shows an event with context: its duration (at least a minute) either side."""
    pad = max(60.0, event.duration_s)
    return max(log_span_s[0], event.start_s - pad), min(log_span_s[1], event.end_s + pad)
