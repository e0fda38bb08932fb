"""Live sources: a whole log replayed as if it were being written, or a file that is being written.

Both give :class:`~drilldiag.live.incremental.LiveUpdate` from ``advance(log_seconds)``; the dashboard's
Live view drives either from a timer, so that a demonstration at 1× to 50× and a real rig's growing file
go through the very same incremental diagnosis.
"""

from __future__ import annotations

from typing import Protocol

from drilldiag.live.follower import FileFollower
from drilldiag.live.incremental import LiveDiagnosis, LiveUpdate, LogMonitor
from drilldiag.live.rows import usable_samples
from drilldiag.logs.log import Log


class LiveSource(Protocol):
    """What a live view reads: updates as log time passes, the thresholds, and whether it is over."""

    @property
    def done(self) -> bool: ...

    @property
    def thresholds(self) -> tuple[float, float] | None: ...

    def advance(self, log_seconds: float, max_rows: int) -> LiveUpdate: ...


class LogReplay:
    """A log read to the diagnosis ``log_seconds`` at a time (at most ``max_rows`` rows per call)."""

    def __init__(self, log: Log, live: LiveDiagnosis) -> None:
        self.log, self.live = log, live
        self._samples = usable_samples(log)
        self._next = 0
        self.time_s = float(log.time_s[0]) if len(log) else 0.0

    @property
    def done(self) -> bool:
        return self._next >= len(self._samples)

    @property
    def thresholds(self) -> tuple[float, float]:
        return self.live.thresholds

    def advance(self, log_seconds: float, max_rows: int) -> LiveUpdate:
        """The rows up to ``log_seconds`` past the last call's time; at the log's end, every event ends."""
        if self.done:
            return LiveUpdate()
        until = self.time_s + log_seconds
        stop = self._next
        while stop < len(self._samples) and stop - self._next < max_rows:
            if self._samples[stop]["time_s"] > until:
                break
            stop += 1
        behind = stop - self._next >= max_rows  # the diagnosis cannot keep up: the replay slows down
        update = self.live.push(self._samples[self._next : stop])
        self._next = stop
        self.time_s = float(self._samples[stop - 1]["time_s"]) if behind else until
        if self.done:
            update = LiveUpdate(update.steps, update.changes + self.live.finish())
        return update


class FollowedFile:
    """A CSV log that is being written: each call reads what was appended (the log's own pace)."""

    def __init__(self, path: str, monitor: LogMonitor) -> None:
        self.follower, self.monitor = FileFollower(path), monitor

    @property
    def done(self) -> bool:
        return False

    @property
    def thresholds(self) -> tuple[float, float] | None:
        return self.monitor.live.thresholds if self.monitor.live is not None else None

    def advance(self, log_seconds: float, max_rows: int) -> LiveUpdate:
        """What was appended since the last call (the log's own pace: the arguments do not apply)."""
        got = self.follower.read()
        ended = self.monitor.restart() if got.restarted else ()
        update = self.monitor.push_lines(got.lines) if got.lines else LiveUpdate()
        return LiveUpdate(update.steps, ended + update.changes)
