"""Background diagnoses that start clean and stop when their page is gone.

Dash's DiskcacheManager runs each background callback in its own process and the page polls it for
progress and result. It starts that process as a ``fork()`` of the threaded server, and a fork copies
whatever another thread held at that instant: a cache lock, a pooled database connection, Python's
import lock with a lazy import in flight (each seen to hang a job). A callback marked with
:func:`job_in_child` is instead started from a fork server (``spawn`` where there is none): a clean,
single-threaded process that imported the dashboard once (``PRELOAD``), so a job starts warm and holds
nothing of the server's. The job's function travels pickled (``job_in_child``'s target: a module-level
function with picklable arguments, the Engine among them, which pickles as its constructor's arguments)
and reads and writes the same disk caches as the server.

A closed or reloaded page simply stops polling, and the job would run to its end for nobody. This
manager notes each poll (every poll asks ``get_result``) and a watchdog thread in the server terminates
a job that has not been polled for ``abandoned_after_s``.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import psutil
from dash import DiskcacheManager

from .signed_disk import private_cache

WATCH_PERIOD_S = 1.0
#: How a job's process starts: from a fork server (a clean process, never a fork of the threaded
#: server), or spawned where the platform has no fork server (Windows, where spawn is the default).
START_METHOD = "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
#: What the fork server imports once, before any job: the dashboard and the core's diagnosis.
PRELOAD = ("drilldiag_app", "drilldiag.pipeline.diagnoser", "drilldiag.logs")


def job_in_child(target: Callable[..., Any]) -> Callable[[Callable], Callable]:
    """Mark a background callback to run as ``target`` in a clean child process: ``target`` takes the
    callback's own arguments (the progress setter first) and must pickle (a module-level function, or a
    functools.partial of one with picklable arguments)."""

    def mark(fn: Callable) -> Callable:
        fn.job_in_child = target
        return fn

    return mark


@dataclass(frozen=True)
class ChildJob:
    """Dash's job function for a :func:`job_in_child` callback, in a form that pickles: in the child it
    reopens the jobs cache and runs Dash's own job wrapper (progress, errors, result) around ``target``."""

    target: Callable[..., Any]
    progress: Any
    cache_root: Path
    cache_name: str

    def __call__(self, result_key, progress_key, args, context, expire=None) -> None:
        cache = private_cache(self.cache_root, self.cache_name)
        job = DiskcacheManager(cache).make_job_fn(self.target, self.progress)
        job(result_key, progress_key, args, context, expire=expire)


class WatchedDiskcacheManager(DiskcacheManager):
    """``cache_root``/``cache_name``: where ``cache`` lives (app.server.signed_disk.private_cache), for a
    child process to open it again."""

    def __init__(
        self,
        cache,
        abandoned_after_s: float,
        cache_root: Path | None = None,
        cache_name: str = "jobs",
        **kwargs,
    ) -> None:
        self.cache_root, self.cache_name = cache_root, cache_name
        super().__init__(cache, **kwargs)
        self.abandoned_after_s = abandoned_after_s
        self._lock = threading.Lock()
        self._jobs: dict[int, str] = {}  # pid -> result key, for jobs started by this process
        self._polled: dict[str, float] = {}  # result key -> monotonic time of the last poll
        self._started: dict[int, psutil.Process] = {}  # pid -> its process, as started here
        self._watchdog: threading.Thread | None = None

    def make_job_fn(self, fn, progress, key=None):
        target = getattr(fn, "job_in_child", None)
        if target is None or self.cache_root is None:
            return super().make_job_fn(fn, progress, key)
        return ChildJob(target, progress, self.cache_root, self.cache_name)

    def call_job_fn(self, key, job_fn, args, context):
        if isinstance(job_fn, ChildJob):
            pid = _start_in_child(job_fn, key, self._make_progress_key(key), args, context, self._expiry())
        else:
            pid = super().call_job_fn(key, job_fn, args, context)
        with self._lock:
            self._jobs[pid] = key
            self._polled[key] = time.monotonic()
            with contextlib.suppress(psutil.NoSuchProcess):  # else it has already ended
                self._started[pid] = psutil.Process(pid)
            if self._watchdog is None:
                self._watchdog = threading.Thread(target=self._watch, name="abandoned-jobs", daemon=True)
                self._watchdog.start()
        return pid

    def terminate_job(self, job):
        # The fork server reaps a job the moment it ends (a fork of the server stayed a zombie until this
        # process reaped it): its pid can vanish between Dash's checks, or belong to a new process.
        if job is None or self._ended(int(job)):
            return
        with contextlib.suppress(psutil.NoSuchProcess):
            super().terminate_job(job)

    def job_running(self, job):
        if self._ended(int(job)):
            return False
        try:
            return super().job_running(job)
        except psutil.NoSuchProcess:
            return False

    def _ended(self, pid: int) -> bool:
        """A job started here whose process is gone (psutil compares its start time: a reused pid is
        another process)."""
        process = self._started.get(pid)
        return process is not None and not process.is_running()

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
            self._started.pop(pid, None)

    def _watch(self) -> None:
        # SystemExit is a request to stop this thread (dash.testing stops a server's threads so).
        with contextlib.suppress(SystemExit):
            while True:
                time.sleep(WATCH_PERIOD_S)
                for pid in self.abandoned(time.monotonic()):
                    self.terminate_job(pid)
                    self._forget(pid)

    def _expiry(self) -> float | None:
        # DiskcacheManager.call_job_fn's rule: a result nobody polls for expires after a day.
        if self.expire is None and self.cache_by is None:
            return self.UNCACHED_RESULT_EXPIRE
        return self.expire


def start_job_server() -> None:
    """Start the fork server now (it imports ``PRELOAD``, seconds) rather than on the first diagnosis."""
    if START_METHOD == "forkserver":
        from multiprocessing import forkserver

        _starter()
        forkserver.ensure_running()


def _starter():
    starter = multiprocessing.get_context(START_METHOD)
    if START_METHOD == "forkserver":
        starter.set_forkserver_preload(list(PRELOAD))
    return starter


def _start_in_child(job: ChildJob, key: str, progress_key: str, args, context, expire) -> int:
    process = _starter().Process(
        target=job, args=(key, progress_key, args, dict(context)), kwargs={"expire": expire}
    )
    process.start()
    return process.pid
