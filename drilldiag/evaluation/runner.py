"""Run many evaluation runs on a process pool, resumably, with a progress line.

Each finished run writes ``<folder>/runs/<key>.json`` (key = hash of its description, written atomically
through a temporary file), so an interrupted evaluation picks up where it stopped: runs whose file exists
are read back instead of redone. Runs execute in this process, on a local process pool, or through a
``mapper`` — the fleet executor's ``map`` (:mod:`drilldiag.fleet.executor`, ``evaluate --scheduler``) —
whose results come back here to be written, so remote workers need no shared folder.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from contextlib import contextmanager
from functools import partial
from pathlib import Path
from typing import Any, TextIO

from drilldiag.evaluation.scenarios import run_key

Executor = Callable[[dict], dict]
#: map(fn, items) -> (index, fn(item)) pairs as they finish (drilldiag.fleet.executor.FleetExecutor.map).
Mapper = Callable[[Callable[[Any], Any], Sequence[Any]], Iterator[tuple[int, Any]]]
#: How often the pool loop looks for finished result files (s).
POLL_S = 2.0


def result_path(folder: Path, run: dict) -> Path:
    return folder / "runs" / f"{run_key(run)}.json"


def _write_atomically(path: Path, payload: dict) -> None:
    tmp = path.with_suffix(f".tmp{os.getpid()}")
    tmp.write_text(json.dumps(payload, allow_nan=True), encoding="utf-8")
    tmp.replace(path)


def _execute_timed(execute: Executor, run: dict) -> dict:
    """The stored payload of one run: its key, description, result and compute time."""
    started = time.perf_counter()
    result = execute(run)
    return {"key": run_key(run), "run": run, "result": result, "seconds": time.perf_counter() - started}


def _execute_and_store(execute: Executor, run: dict, path: Path) -> dict:
    payload = _execute_timed(execute, run)
    _write_atomically(path, payload)
    return payload


@contextmanager
def _single_threaded_workers() -> Iterator[None]:
    """Workers spawned inside inherit one BLAS thread each: two busy processes already fill two cores."""
    names = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
    saved = {n: os.environ.get(n) for n in names}
    os.environ.update(dict.fromkeys(names, "1"))
    try:
        yield
    finally:
        for n, v in saved.items():
            if v is None:
                os.environ.pop(n, None)
            else:
                os.environ[n] = v


class Progress:
    """One progress line: done/total, percentage, elapsed time and an estimate of the time left."""

    def __init__(self, total: int, already: int, stream: TextIO | None) -> None:
        self.total, self.done, self.already = total, already, already
        self.stream = stream
        self.started = time.monotonic()

    def advance(self) -> None:
        self.done += 1
        self.show()

    def show(self) -> None:
        if self.stream is None:
            return
        elapsed = time.monotonic() - self.started
        fresh = self.done - self.already
        left = (self.total - self.done) * elapsed / fresh if fresh else float("nan")
        eta = f"{left / 60:.1f} min left" if fresh else "estimating"
        pct = 100.0 * self.done / self.total if self.total else 100.0
        end = "\r" if self.stream.isatty() and self.done < self.total else "\n"
        self.stream.write(
            f"evaluate: {self.done}/{self.total} runs ({pct:.0f} %), "
            f"{self.already} reused, {elapsed / 60:.1f} min elapsed, {eta}{end}"
        )
        self.stream.flush()


def _run_pool(todo: list[tuple[dict, Path]], execute: Executor, workers: int, bar: Progress) -> None:
    """Run on a spawn-context process pool until every run's result file exists.

    Completion is read from the result files (written atomically by the worker as its last act) as well
    as from the futures: on this machine a long evaluation once stopped receiving futures' results while
    the workers went on writing files, so the files are the record that counts. Worker errors still
    surface through the futures.
    """
    spawn = multiprocessing.get_context("spawn")
    with _single_threaded_workers():
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=spawn)
        try:
            pending = {pool.submit(_execute_and_store, execute, r, p): p for r, p in todo}
            while pending:
                done, _ = wait(pending, timeout=POLL_S, return_when=FIRST_COMPLETED)
                for future in done:
                    future.result()
                finished = [f for f in pending if f in done or pending[f].exists()]
                for future in finished:
                    del pending[future]
                    bar.advance()
        finally:
            pool.shutdown(wait=False, cancel_futures=True)


def finished(runs: Sequence[dict], folder: Path) -> list[dict]:
    """The stored payloads of the runs already finished, in run order (nothing is executed)."""
    paths = [result_path(Path(folder), r) for r in runs]
    return [json.loads(p.read_text(encoding="utf-8")) for p in paths if p.exists()]


def run_all(
    runs: Sequence[dict],
    folder: Path,
    execute: Executor,
    workers: int = 2,
    progress: TextIO | None = sys.stderr,
    mapper: Mapper | None = None,
) -> list[dict]:
    """Execute every run not already stored in ``folder``; return all stored payloads in run order.

    ``execute(run) -> dict`` must be a module-level function (it is sent to worker processes). With
    ``mapper`` the runs go through it (``workers`` is then unused); else with ``workers=1`` they execute
    in this process (for debugging and tests), with more on a local process pool.
    """
    folder = Path(folder)
    (folder / "runs").mkdir(parents=True, exist_ok=True)
    paths = [result_path(folder, r) for r in runs]
    todo = [(r, p) for r, p in zip(runs, paths, strict=True) if not p.exists()]
    bar = Progress(len(runs), len(runs) - len(todo), progress)
    bar.show()
    if mapper is not None:
        for i, payload in mapper(partial(_execute_timed, execute), [r for r, _ in todo]):
            _write_atomically(todo[i][1], payload)
            bar.advance()
    elif workers <= 1:
        for run, path in todo:
            _execute_and_store(execute, run, path)
            bar.advance()
    elif todo:
        _run_pool(todo, execute, workers, bar)
    return [json.loads(p.read_text(encoding="utf-8")) for p in paths]
