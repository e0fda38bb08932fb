"""Background diagnoses that stop when their page is gone.

Dash's DiskcacheManager runs each background callback in its own process and the page polls it for
progress and result. A closed or reloaded page simply stops polling, and the job would run to its end
for nobody. This manager notes each poll (every poll asks ``get_result``) and a watchdog thread in the
server terminates a job that has not been polled for ``abandoned_after_s``.
"""

from __future__ import annotations

import contextlib
import threading
import time

from dash import DiskcacheManager

WATCH_PERIOD_S = 1.0


class WatchedDiskcacheManager(DiskcacheManager):
    def __init__(self, cache, abandoned_after_s: float, **kwargs) -> None:
        super().__init__(cache, **kwargs)
        self.abandoned_after_s = abandoned_after_s
        self._lock = threading.Lock()
        self._jobs: dict[int, str] = {}  # pid -> result key, for jobs started by this process
        self._polled: dict[str, float] = {}  # result key -> monotonic time of the last poll
        self._watchdog: threading.Thread | None = None

    def call_job_fn(self, key, job_fn, args, context):
        pid = super().call_job_fn(key, job_fn, args, context)
        with self._lock:
            self._jobs[pid] = key
            self._polled[key] = time.monotonic()
            if self._watchdog is None:
                self._watchdog = threading.Thread(target=self._watch, name="abandoned-jobs", daemon=True)
                self._watchdog.start()
        return pid

    def get_result(self, key, job):
        with self._lock:
            if key in self._polled:
                self._polled[key] = time.monotonic()
        return super().get_result(key, job)

    def abandoned(self, now: float) -> list[int]:
        """Jobs still running whose page has not polled for abandoned_after_s; finished ones forgotten."""
        with self._lock:
            jobs = list(self._jobs.items())
        stale = []
        for pid, key in jobs:
            if not self.job_running(pid):
                self._forget(pid)
            elif now - self._polled.get(key, now) > self.abandoned_after_s:
                stale.append(pid)
        return stale

    def _forget(self, pid: int) -> None:
        with self._lock:
            key = self._jobs.pop(pid, None)
            self._polled.pop(key, None)

    def _watch(self) -> None:
        # SystemExit is a request to stop this thread (dash.testing stops a server's threads so).
        with contextlib.suppress(SystemExit):
            while True:
                time.sleep(WATCH_PERIOD_S)
                for pid in self.abandoned(time.monotonic()):
                    self.terminate_job(pid)
                    self._forget(pid)
