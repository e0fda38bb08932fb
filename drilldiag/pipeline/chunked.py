"""Stages 1-5 of a batch run, the long ones chunk by chunk: a long log's residual, whitened and GLRT
working arrays are never held whole (docs/method.md, "Memory of a long run").

The observer and the rig state (stages 1-2) run over the whole log: their outputs are kept (the estimates
are a result, the rig state one byte a row). Then, for each chunk of ``chunk_rows`` rows in time order:

3. the reference tracker goes on from the chunk before (:class:`~.front_end.Tracking`);
4. the chunk is whitened with the residuals' last ``order`` rows before it (the AR filter of a sample
   reads only those, :mod:`drilldiag.estimation.whitening`);
5. the detection GLRTs, each with the N_D − 1 rows before the chunk, then each run's alarms, then the
   localization GLRTs where some run alarms, with N_I − 1 rows of history (:mod:`.statistics`).

What is kept for the decisions (stage 7): the GLRT traces and window starts, the alarms, the valid mask
and the flow deviation of every row, and of the residual and whitened traces only the rows a decision
reads, the ``tail`` rows ending at each alarmed sample (:class:`~.front_end.KeptRows`).

Every one of these stages is causal and reads a bounded past that the history carried over covers, and
each row's arithmetic is the same whatever rows precede it in the array, so any chunk size gives the
numbers of one chunk spanning the log, bit for bit (``tests/pipeline/test_chunked.py``).
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from drilldiag.detection import glrt
from drilldiag.errors import DrilldiagError
from drilldiag.estimation.observer import AdaptiveObserver
from drilldiag.logs.log import Log
from drilldiag.masks import true_runs
from drilldiag.pipeline.front_end import (
    FrontEndModels,
    FrontEndTrace,
    KeptRows,
    Tracking,
    channel_names,
    observe,
    raw_channels,
    whiten,
)
from drilldiag.pipeline.progress import Progress
from drilldiag.pipeline.statistics import traces
from drilldiag.pipeline.stored import Scratch
from drilldiag.well import WellConfig

#: Rows per chunk: one hour at 10 Hz. The working arrays of a chunk are a few MB; the history carried
#: over (at most the longest window, 400 rows) is recomputed once a chunk, about 1 % of its GLRT work.
CHUNK_ROWS = 36_000

Traces = tuple[dict[str, np.ndarray], dict[str, np.ndarray]]


@dataclass(frozen=True)
class Glrts:
    """A set of GLRT statistics to trace: the channels they read (Θ_D or Θ_I) and their window."""

    statistics: Mapping[str, glrt.Statistic]
    channels: slice
    window: int
    min_window: int


@dataclass(frozen=True)
class Watch:
    """One run's detector: the keys of the detection and localization traces it reads, its alarm rule
    on the detection traces (:meth:`~.decision.Judge.detector_alarm`) and the rows of history its
    decisions read (:attr:`~.decision.Judge.tail_length`)."""

    detection: Hashable
    localization: Hashable
    alarm: Callable[[dict[str, np.ndarray]], np.ndarray]
    tail: int


@dataclass(frozen=True)
class ChunkedRun:
    """What stages 1-5 give the decisions: the front end's trace, each key's traces and window starts,
    each watch's alarms (valid rows where its detector exceeds its threshold) and, per localization key,
    the rows where its traces were computed (the union of its watches' alarms; the very alarm array when
    one watch reads them)."""

    fe: FrontEndTrace
    detection: dict[Hashable, Traces]
    localization: dict[Hashable, Traces]
    alarms: list[np.ndarray]
    wanted: dict[Hashable, np.ndarray]


def run_in_chunks(
    well: WellConfig,
    log: Log,
    models: FrontEndModels,
    detection: Mapping[Hashable, Glrts],
    localization: Mapping[Hashable, Glrts],
    watches: Sequence[Watch],
    chunk_rows: int = CHUNK_ROWS,
    sensor_fault: np.ndarray | None = None,
    told: Progress | None = None,
    scratch: Scratch | None = None,
) -> ChunkedRun:
    """Stages 1-5 over a whole log (``sensor_fault``: see :func:`~.front_end.observe`; ``told``:
    :mod:`.progress`), the tracking, whitening and GLRTs ``chunk_rows`` rows at a time; ``scratch``:
    where the estimates, traces and window starts are held (:class:`~.stored.Scratch`; in memory by
    default), its pages released after each chunk."""
    if int(chunk_rows) != chunk_rows or chunk_rows < 1:
        raise DrilldiagError(f"chunk_rows must be a positive integer, got {chunk_rows}")
    told = told or Progress()
    observer = AdaptiveObserver(well, models.observer_settings, models.friction, layout=models.layout)
    told.stage("observer")
    # Without the raw channels (64 B a row): each chunk takes its own rows from the estimates.
    scratch = scratch or Scratch()
    estimates, q_p, state = observe(well, log, observer, models.rig, sensor_fault, told.rows)
    estimates = scratch.frame("estimates", estimates)
    n, c = len(estimates), len(channel_names(models.layout))
    n_d = len(models.layout.detection_channels)
    order = max(models.whitening_detection.order, models.whitening_localization.order)
    tail = max(w.tail for w in watches)
    windows = [g.window for g in (*detection.values(), *localization.values())]
    history = max(order, tail - 1, *(w - 1 for w in windows))

    tracking = Tracking(models.reference, models.reference_settings, log.sample_period_s)
    flow, valid = np.empty(n), np.empty(n, dtype=bool)
    det = {key: _Trace(n, scratch, f"detection-{i}") for i, key in enumerate(detection)}
    loc = {key: _Trace(n, scratch, f"localization-{i}") for i, key in enumerate(localization)}
    alarms = [np.zeros(n, dtype=bool) for _ in watches]
    readers = {key: [i for i, w in enumerate(watches) if w.localization == key] for key in localization}
    wanted = {key: alarms[i[0]] if len(i) == 1 else np.zeros(n, dtype=bool) for key, i in readers.items()}
    kept_residual, kept_whitened = _Keeper(), _Keeper()
    # The last `history` rows before the chunk: residual, whitened, valid.
    past = (np.empty((0, c)), np.empty((0, c)), np.empty(0, dtype=bool))

    for a in range(0, n, chunk_rows):
        b = min(a + chunk_rows, n)
        residual, flow[a:b] = tracking.rows(
            raw_channels(estimates.iloc[a:b], models.layout), q_p[a:b], state[a:b]
        )
        told.part("reference tracking", b / n)
        h = len(past[0])  # rows of history: row a − h of the log is row 0 of x
        x = np.concatenate((past[0], residual))
        lead = min(h, order)
        white = whiten(x[h - lead :], models.whitening_detection, models.whitening_localization, n_d)
        told.part("whitening", b / n)
        ok = np.all(np.isfinite(residual), axis=1)
        valid[a:b] = ok
        w, okx = np.concatenate((past[1], white[lead:])), np.concatenate((past[2], ok))
        chunk = np.zeros(len(x), dtype=bool)
        chunk[h:] = True
        inside = _inside(told, "detection GLRTs", a, b, n)
        for key, spec in detection.items():
            det[key].put(a, h, _traces(spec, w, x, okx, chunk, inside))
        told.part("detection GLRTs", b / n)
        alarmed = [ok & watch.alarm(det[watch.detection].rows(a, b)) for watch in watches]
        for i, alarm in enumerate(alarmed):
            alarms[i][a:b] = alarm
        for key, spec in localization.items():
            here = np.logical_or.reduce([alarmed[i] for i in readers[key]])
            if len(readers[key]) > 1:
                wanted[key][a:b] = here
            mask = chunk.copy()
            mask[h:] = here
            loc[key].put(a, h, _traces(spec, w, x, okx, mask, _inside(told, "localization GLRTs", a, b, n)))
        told.part("localization GLRTs", b / n)

        # The rows a decision at an alarmed sample k reads: k − tail + 1 .. k (the history covers them).
        decided = np.zeros(len(x), dtype=bool)
        decided[h:] = np.logical_or.reduce(alarmed)
        counts = np.concatenate(([0], np.cumsum(decided)))
        ends = np.minimum(np.arange(len(x)) + tail, len(x))
        for s, e in true_runs(counts[ends] > counts[:-1]):
            kept_residual.add(a - h + s, x[s:e])
            kept_whitened.add(a - h + s, w[s:e])
        past = (x[-history:].copy(), w[-history:].copy(), okx[-history:].copy())
        scratch.release()

    fe = FrontEndTrace(
        estimates,
        q_p,
        state,
        kept_residual.rows((n, c)),
        tracking.noise(c),
        kept_whitened.rows((n, c)),
        valid,
        flow,
    )
    return ChunkedRun(
        fe,
        {key: t.traces() for key, t in det.items()},
        {key: t.traces() for key, t in loc.items()},
        alarms,
        wanted,
    )


def _traces(
    spec: Glrts,
    whitened: np.ndarray,
    residual: np.ndarray,
    valid: np.ndarray,
    mask: np.ndarray,
    progress: Callable[[float], None] | None,
) -> Traces:
    """``spec``'s traces on the rows of ``mask`` (:func:`~.statistics.traces`), their channels taken."""
    ch = spec.channels
    return traces(
        spec.statistics, whitened[:, ch], residual[:, ch], valid, spec.window, spec.min_window, mask, progress
    )


def _inside(told: Progress, stage: str, a: int, b: int, n: int) -> Callable[[float], None] | None:
    """The progress hook of a stage working on rows a..b−1 of n (None when nothing is reported)."""
    if told.rows is None:
        return None
    return lambda fraction: told.part(stage, (a + fraction * (b - a)) / n)


class _Trace:
    """Whole-log traces and window starts filled chunk by chunk (NaN and −1 where not computed)."""

    def __init__(self, n: int, scratch: Scratch, name: str) -> None:
        self._n, self._scratch, self._name = n, scratch, name
        self._g: dict[str, np.ndarray] = {}
        self._start: dict[str, np.ndarray] = {}

    def put(self, a: int, h: int, chunk: Traces) -> None:
        """The traces of rows a..: ``chunk``'s from its row h on (its row 0 is row a − h of the log)."""
        g, start = chunk
        for name in g:
            if name not in self._g:
                row = g[name].shape[1:]
                # int32 holds any row of a log (2³¹ rows is 7 years at 10 Hz) in half of int64's memory.
                layout = {"g": (np.dtype(float), row), "start": (np.dtype(np.int32), row)}
                # Not filled: every chunk sets all of its rows (NaN and −1 where not computed).
                made = self._scratch.arrays(f"{self._name}-{name}", self._n, layout)
                self._g[name], self._start[name] = made["g"], made["start"]
            b = a + len(g[name]) - h
            self._g[name][a:b] = g[name][h:]
            st = start[name][h:]
            self._start[name][a:b] = np.where(st >= 0, st + (a - h), -1)

    def rows(self, a: int, b: int) -> dict[str, np.ndarray]:
        return {name: g[a:b] for name, g in self._g.items()}

    def traces(self) -> Traces:
        return self._g, self._start


class _Keeper:
    """Collects rows of a trace in time order into kept stretches (:class:`~.front_end.KeptRows`);
    rows given again (the history of the next chunk) are kept once."""

    def __init__(self) -> None:
        self._starts: list[int] = []
        self._pieces: list[list[np.ndarray]] = []
        self._until = 0  # rows before this one are kept or dropped for good

    def add(self, first: int, rows: np.ndarray) -> None:
        skip = max(0, self._until - first)
        rows, first = rows[skip:], first + skip
        if not len(rows):
            return
        if self._pieces and first == self._until:
            self._pieces[-1].append(rows.copy())
        else:
            self._starts.append(first)
            self._pieces.append([rows.copy()])
        self._until = first + len(rows)

    def rows(self, shape: tuple[int, int]) -> KeptRows:
        # Column-major, as the whole-log trace made from the estimates frame is: a decision's window
        # means then sum each channel's contiguous values pairwise, as they always did (row-major rows
        # would be summed one after the other, different in the last bit).
        blocks = tuple(np.asfortranarray(np.concatenate(p)) for p in self._pieces)
        return KeptRows(tuple(self._starts), blocks, shape)
