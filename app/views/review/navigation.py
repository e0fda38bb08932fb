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


#: Half the time range a jump to a time shows either side of it [s].
JUMP_HALF_WINDOW_S = 300.0


def parse_clock(text: str | None) -> float | None:
    """Seconds of an "h:mm:ss", "mm:ss" or plain seconds text (as format_clock writes); None otherwise."""
    parts = (text or "").strip().split(":")
    if not parts[0] or len(parts) > 3:
        return None
    try:
        values = [float(p) for p in parts]
    except ValueError:
        return None
    if any(v < 0 for v in values) or any(v >= 60 for v in values[1:]):
        return None
    seconds = 0.0
    for v in values:
        seconds = seconds * 60 + v
    return seconds


def time_window(time_s: float, log_span_s: tuple[float, float]) -> tuple[float, float]:
    """The range shown for a jump to a time: JUMP_HALF_WINDOW_S either side, inside the log."""
    return max(log_span_s[0], time_s - JUMP_HALF_WINDOW_S), min(log_span_s[1], time_s + JUMP_HALF_WINDOW_S)
