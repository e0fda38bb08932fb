"""What the Live view shows of one live source, kept server-side per browser session: the last minutes
of steps, the latest state of every event, which events the operator acknowledged, and the banner.

The banner shows the newest event that is still open, or that ended but was never acknowledged (an
alarm the operator has not seen must not vanish because it ended); acknowledging keeps an open event on
the banner, marked as acknowledged.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from dataclasses import dataclass

import numpy as np

from drilldiag.detection.events import Event
from drilldiag.live.changes import EventChange
from drilldiag.live.replay import LiveSource
from drilldiag.pipeline.stream import StreamStep

#: Log time the rolling plots show [s].
HISTORY_S = 300.0
#: Wall time one tick may spend diagnosing [s]: a tick that outlasts the timer's period is overtaken by
#: the next one, and the browser drops the older answer, so the rows per tick follow the measured speed.
TICK_BUDGET_S = 0.4
#: Rows of the first tick, before any speed is measured.
FIRST_ROWS = 50
#: Estimate columns the rolling plots draw (docs/method.md: Δq̂ for the flows, θ̂ for the frictions)...
ESTIMATE_COLUMNS = ("dq_hat", "theta_d", "theta_b", "theta_a")
#: ...and a reduced layout's friction group, which they draw in place of its members when the stream
#: estimates one (drilldiag.logs.layout).
GROUP_COLUMNS = ("theta_db", "theta_dba")


@dataclass(frozen=True)
class Banner:
    """The event on the alarm banner: its id, its state, whether it is open and acknowledged."""

    event_id: int
    event: Event
    open: bool
    acknowledged: bool


class LiveBoard:
    """One live source as the view sees it; ``advance`` moves it on, the properties read it."""

    def __init__(self, source: LiveSource, label: str, history_s: float = HISTORY_S) -> None:
        self.source, self.label, self.history_s = source, label, history_s
        self.rows = 0
        self._steps: deque[StreamStep] = deque()
        self._events: dict[int, EventChange] = {}
        self._acknowledged: set[int] = set()
        #: Held by a callback while it moves the board on and reads it: the server is threaded, and a slow
        #: tick must not run beside the next one on the same stream.
        self.lock = threading.Lock()
        self._rows_per_s: float | None = None

    def advance(self, log_seconds: float, max_rows: int) -> tuple[EventChange, ...]:
        """Move the source on by ``log_seconds``, by at most ``max_rows`` rows and what TICK_BUDGET_S of
        wall time allows at the speed measured so far (a loaded machine replays slower, never stalls)."""
        allowed = FIRST_ROWS if self._rows_per_s is None else int(self._rows_per_s * TICK_BUDGET_S)
        started = time.perf_counter()
        update = self.source.advance(log_seconds, max(1, min(max_rows, allowed)))
        spent = time.perf_counter() - started
        if len(update.steps) >= FIRST_ROWS // 2 and spent > 0:
            self._rows_per_s = len(update.steps) / spent
        self.rows += len(update.steps)
        self._steps.extend(update.steps)
        if self._steps:
            oldest = self._steps[-1].time_s - self.history_s
            while self._steps[0].time_s < oldest:
                self._steps.popleft()
        for change in update.changes:
            self._events[change.id] = change
        return update.changes

    @property
    def time_s(self) -> float | None:
        """Log time of the newest row diagnosed (None before the first)."""
        return self._steps[-1].time_s if self._steps else None

    @property
    def rig_state(self) -> str | None:
        return self._steps[-1].rig_state if self._steps else None

    @property
    def events(self) -> list[EventChange]:
        """The latest change of every event, in order of id."""
        return [self._events[k] for k in sorted(self._events)]

    def acknowledge(self) -> None:
        """The operator has seen every event reported so far."""
        self._acknowledged |= set(self._events)

    @property
    def banner(self) -> Banner | None:
        shown = [c for c in self._events.values() if c.kind != "end" or c.id not in self._acknowledged]
        if not shown:
            return None
        newest = max(shown, key=lambda c: c.id)
        return Banner(newest.id, newest.event, newest.kind != "end", newest.id in self._acknowledged)

    def history(self) -> dict[str, np.ndarray]:
        """The last ``history_s`` of log time: time_s, g_detection, g_localization, alarm, estimates."""
        steps = list(self._steps)
        out = {
            "time_s": np.array([s.time_s for s in steps], dtype=float),
            "g_detection": np.array([s.g_detection for s in steps], dtype=float),
            "g_localization": np.array([s.g_localization for s in steps], dtype=float),
            "alarm": np.array([s.alarm for s in steps], dtype=bool),
        }
        groups = [c for c in GROUP_COLUMNS if steps and c in steps[-1].estimates]
        for column in (*ESTIMATE_COLUMNS, *groups):
            out[column] = np.array([float(s.estimates.get(column, np.nan)) for s in steps], dtype=float)
        return out
