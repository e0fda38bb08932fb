"""Stages 1-4 of the diagnosis: from log rows to the residual channels the GLRTs read.

1. the adaptive observer (eq. 5-7) gives Θ_D = [θ̂_d, θ̂_b, θ̂_a, Δq̂] and Θ_I = [θ̂_a,1..θ̂_a,N] (eq. 4),
   the "raw" channels, in the order of :func:`channel_names` (a reduced sensor layout has fewer:
   :class:`~drilldiag.logs.layout.SensorLayout`);
2. the rig state from the pump flows and the observer's condition (8) (:mod:`.rigstate`);
3. residuals against the H0 reference that follows the operating point (:mod:`.reference`);
4. white-filtering fitted on H0, each monitored stretch with a fresh warm start.

:func:`drilldiag.pipeline.chunked.run_in_chunks` does it for a whole log, chunk by chunk (with the GLRTs
of stage 5), and :class:`FrontEndStream` one sample at a time, with the same numbers; both read the
fitted models as a :class:`FrontEndModels`.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from drilldiag.estimation.observer import AdaptiveObserver, ObserverSettings
from drilldiag.estimation.whitening import WhiteningFilter
from drilldiag.friction_laws import FrictionModel
from drilldiag.logs import columns
from drilldiag.logs.layout import SensorLayout
from drilldiag.logs.log import Log
from drilldiag.masks import true_runs
from drilldiag.pipeline import rigstate
from drilldiag.pipeline.reference import ReferenceModel, ReferenceSettings, ReferenceTracker
from drilldiag.pipeline.results import compact_codes
from drilldiag.well import WellConfig

#: Θ_D of eq. 4 with the full layout, the detection channels, in the order of every residual array.
DETECTION_CHANNELS = ("theta_d", "theta_b", "theta_a", "dq_hat")


def channel_names(layout: SensorLayout) -> list[str]:
    """Θ_D then Θ_I (eq. 4) of the layout, the order of every residual and whitened array."""
    return [*layout.detection_channels, *layout.localization_channels]


def raw_channels(estimates: pd.DataFrame, layout: SensorLayout) -> np.ndarray:
    """(n, channels) the channels of every row of the observer's estimates."""
    return estimates[channel_names(layout)].to_numpy(dtype=float)


def raw_row(estimate: Mapping[str, float], layout: SensorLayout) -> np.ndarray:
    """(channels,) the channels of one observer step."""
    return np.array([float(estimate[c]) for c in channel_names(layout)])


def observer_ok(adapting: np.ndarray | bool, raw: np.ndarray) -> np.ndarray:
    """The observer's condition for the rig state: adapting (condition (8) holds) and every channel
    finite; for rows (n,) or one sample (a scalar)."""
    return np.asarray(adapting, dtype=bool) & np.all(np.isfinite(raw), axis=-1)


@dataclass(frozen=True)
class FrontEndModels:
    """What stages 1-4 read from a calibration."""

    friction: FrictionModel
    observer_settings: ObserverSettings
    rig: rigstate.RigStateSettings
    reference: ReferenceModel
    reference_settings: ReferenceSettings
    whitening_detection: WhiteningFilter
    whitening_localization: WhiteningFilter
    layout: SensorLayout


@dataclass(frozen=True)
class NoiseSteps:
    """The noise ratio in force at each sample of a log, (c,) per sample, held as its steps: it changes
    only where the tracker accepts a re-reference (:class:`ReferenceTracker`), so a day at 10 Hz needs a
    few hundred rows instead of 864,000 (55 MB with 8 channels). ``noise[k]`` is sample k's ratio."""

    starts: np.ndarray  # (m,) the first sample of each step, ascending; starts[0] == 0 for a non-empty log
    values: np.ndarray  # (m, c) the ratio from that sample on
    n: int  # samples

    def __len__(self) -> int:
        return self.n

    def __getitem__(self, k: int) -> np.ndarray:
        if not -self.n <= k < self.n:
            raise IndexError(f"sample {k} outside a trace of {self.n}")
        return self.values[np.searchsorted(self.starts, k % self.n, side="right") - 1]

    def to_array(self) -> np.ndarray:
        """(n, c) every sample's ratio (for tests and plots: a day's worth is 55 MB)."""
        lengths = np.diff(np.append(self.starts, self.n))
        return np.repeat(self.values, lengths, axis=0)


@dataclass(frozen=True)
class KeptRows:
    """A per-sample (n, c) trace of which only some stretches of rows are kept: in a batch run, the
    residual and whitened rows that a decision reads, the window ending at each alarmed sample
    (:mod:`drilldiag.pipeline.chunked`); the rest of a day's 64 B a row each is never held.
    ``trace[a:b]`` gives rows a..b−1 when one kept stretch holds them all."""

    starts: tuple[int, ...]  # the first row of each kept stretch, ascending
    blocks: tuple[np.ndarray, ...]  # (its rows, c) each
    shape: tuple[int, int]

    def __len__(self) -> int:
        return self.shape[0]

    def __getitem__(self, rows: slice) -> np.ndarray:
        if not isinstance(rows, slice):
            raise TypeError(f"a kept-rows trace is read by slices of rows, not {rows!r}")
        a, b, step = rows.indices(self.shape[0])
        if step != 1:
            raise IndexError(f"a kept-rows trace is read by contiguous rows, not a step of {step}")
        if b <= a:
            return np.empty((0, self.shape[1]))
        i = bisect_right(self.starts, a) - 1
        if i >= 0 and b <= self.starts[i] + len(self.blocks[i]):
            return self.blocks[i][a - self.starts[i] : b - self.starts[i]]
        raise IndexError(
            f"rows {a}..{b - 1} of the trace were not kept (only the windows ending at alarmed samples are)"
        )


@dataclass(frozen=True)
class FrontEndTrace:
    """Per-sample results of stages 1-4 over a log (the raw channels are the ``estimates`` columns of
    :func:`channel_names`; not kept twice: a day at 10 Hz holds them in 53 MB).

    The residual, whitened and noise traces are what stages 5-7 read: a batch run keeps of the first two
    only the rows its decisions read (:class:`KeptRows`); once a run has decided, :meth:`decided` drops
    them (the Diagnosis does not hold them)."""

    estimates: pd.DataFrame
    q_p: np.ndarray
    state: pd.Categorical  # rig state, one byte a sample (results.compact_codes)
    residual: np.ndarray | KeptRows
    noise: NoiseSteps
    whitened: np.ndarray | KeptRows
    valid: np.ndarray  # every residual channel finite: the samples the GLRTs may read
    flow_deviation: np.ndarray  # Δq̂ − μ_Δq in L/min, also through transients (.flow_balance)

    def decided(self) -> FrontEndTrace:
        """The trace without the residual, whitened and noise traces (no row of them), for what follows
        the decisions."""
        c = self.residual.shape[1]
        empty = np.empty((0, c))
        return replace(self, residual=empty, whitened=empty, noise=NoiseSteps(np.zeros(0, int), empty, 0))


def observe(
    well: WellConfig,
    log: Log,
    observer: AdaptiveObserver,
    rig: rigstate.RigStateSettings,
    sensor_fault: np.ndarray | None = None,
    progress: Callable[[float], None] | None = None,
) -> tuple[pd.DataFrame, np.ndarray, pd.Categorical]:
    """Stages 1-2: observer estimates, pump flow and rig state per sample (held compactly:
    :func:`~drilldiag.pipeline.results.compact_codes`), with no full-length copy of the raw channels
    (:func:`raw_channels` of the estimates) or of the states' names.

    ``sensor_fault``: samples where a faulty transmitter mutes the diagnosis (drilldiag.sensors); the rig
    state machine reads them as the observer's condition failing, and they are labelled ``sensor_fault``.
    """
    estimates = observer.run(log, progress).frame
    q_p = log.column(columns.PUMP_FLOW)
    # observer_ok, one channel at a time: the estimates' columns are read where they are.
    ok = estimates["adapting"].to_numpy(dtype=bool).copy()
    for name in channel_names(observer.layout):
        ok &= np.isfinite(estimates[name].to_numpy(dtype=float))
    if sensor_fault is not None:
        ok = ok & ~sensor_fault
    # As codes (indices into RIG_STATES): no string array of the states.
    codes = rigstate.classify_codes(
        q_p, ok, rig, log.sample_period_s, log.column(columns.BACKPRESSURE_PUMP_FLOW)
    )
    if sensor_fault is not None:
        codes = np.where(sensor_fault, rigstate.RIG_STATES.index(rigstate.SENSOR_FAULT), codes)
    return estimates, q_p, compact_codes(codes, rigstate.RIG_STATES)


class Tracking:
    """Stage 3 over consecutive pieces of a log, the reference tracker carried from each piece to the
    next (a piece's residuals are those of the whole log's run on its rows): :meth:`rows` gives each
    piece's residuals and flow deviation, :meth:`noise` the noise ratio's steps over all of them."""

    def __init__(self, model: ReferenceModel, settings: ReferenceSettings, dt: float) -> None:
        self._tracker = ReferenceTracker(model, settings, dt)
        # The tracker replaces its noise array when the ratio changes (never writes into it).
        self._starts: list[int] = []
        self._values: list[np.ndarray] = []
        self._current: np.ndarray | None = None
        self._done = 0

    def rows(
        self, raw: np.ndarray, q_p: np.ndarray, state: np.ndarray | pd.Categorical
    ) -> tuple[np.ndarray, np.ndarray]:
        """Residuals (n, c) and flow deviation (n,) in L/min of the next n rows."""
        tracker = self._tracker
        residual = np.empty_like(raw)
        flow = np.empty(len(raw))
        for k, (r, q, s) in enumerate(zip(raw, q_p, state, strict=True)):
            residual[k] = tracker.push(r, float(q), str(s))
            if tracker.noise is not self._current:
                self._current = tracker.noise
                self._starts.append(self._done + k)
                self._values.append(self._current.copy())
            flow[k] = tracker.flow_deviation_lpm
        self._done += len(raw)
        return residual, flow

    def noise(self, channels: int) -> NoiseSteps:
        """The noise ratio in force at each row so far, as its steps."""
        steps = np.array(self._values).reshape(len(self._values), channels)
        return NoiseSteps(np.array(self._starts, dtype=int), steps, self._done)


def track(
    raw: np.ndarray,
    q_p: np.ndarray,
    state: np.ndarray,
    model: ReferenceModel,
    settings: ReferenceSettings,
    dt: float,
) -> tuple[np.ndarray, NoiseSteps, np.ndarray]:
    """Stage 3: residuals (n, c), the noise ratio in force at each sample (its steps), and the flow
    deviation (n,) in L/min that the flow balance reads through transients."""
    tracking = Tracking(model, settings, dt)
    residual, flow = tracking.rows(raw, q_p, state)
    return residual, tracking.noise(raw.shape[1]), flow


def whiten(
    residual: np.ndarray, detection: WhiteningFilter, localization: WhiteningFilter, n_d: int
) -> np.ndarray:
    """Stage 4: Θ_D (the first n_d channels) and Θ_I residuals whitened, each monitored stretch with a
    fresh warm start."""
    segments = true_runs(np.all(np.isfinite(residual), axis=1))
    # Filled half by half: an hstack of the halves would hold the trace twice (55 MB more on a day).
    out = np.empty_like(residual)
    out[:, :n_d] = detection.apply(residual[:, :n_d], segments)
    out[:, n_d:] = localization.apply(residual[:, n_d:], segments)
    return out


@dataclass(frozen=True)
class FrontEndStep:
    """One sample through stages 1-4: rig state, residual, whitened residual, noise ratio, pump flow, the
    observer's estimates (one row of its Estimates frame, for live plots) and the flow deviation."""

    state: str
    residual: np.ndarray
    whitened: np.ndarray
    noise: np.ndarray
    q_p: float
    valid: bool
    estimate: Mapping[str, float]
    flow_deviation: float


class FrontEndStream:
    """Stages 1-4 one sample at a time (the numbers of a batch run); a time gap longer than
    two sample periods restarts the observer."""

    def __init__(self, well: WellConfig, models: FrontEndModels, sample_period_s: float) -> None:
        self.well, self.dt = well, sample_period_s
        self._observer = AdaptiveObserver(
            well, models.observer_settings, models.friction, layout=models.layout
        )
        self._layout = models.layout
        self._rig = rigstate.RigStateMachine(models.rig, sample_period_s)
        self._tracker = ReferenceTracker(models.reference, models.reference_settings, sample_period_s)
        self._white_d = models.whitening_detection.stream()
        self._white_i = models.whitening_localization.stream()
        self._last_t = math.nan
        self._was_valid = False

    def push(self, sample: Mapping[str, float], sensor_fault: bool = False) -> FrontEndStep:
        """``sensor_fault``: a faulty transmitter mutes this sample (as in :func:`observe`)."""
        t = float(sample[columns.TIME])
        if math.isfinite(self._last_t) and t - self._last_t > 2.0 * self.dt:
            self._observer.reset()
        self._last_t = t
        est = self._observer.step(sample)
        raw = raw_row(est, self._layout)
        q_p = float(sample[columns.PUMP_FLOW])
        ok = bool(observer_ok(est["adapting"], raw)) and not sensor_fault
        state = self._rig.push(q_p, ok, float(sample.get(columns.BACKPRESSURE_PUMP_FLOW, 0.0)))
        state = rigstate.SENSOR_FAULT if sensor_fault else state
        x = self._tracker.push(raw, q_p, state)
        valid = bool(np.all(np.isfinite(x)))
        if valid and not self._was_valid:
            # A new monitored stretch: the batch form whitens each finite run with a fresh warm start.
            self._white_d.reset()
            self._white_i.reset()
        self._was_valid = valid
        n_d = len(self._layout.detection_channels)
        w = np.concatenate([self._white_d.push(x[:n_d]), self._white_i.push(x[n_d:])])
        return FrontEndStep(
            state, x, w, self._tracker.noise, q_p, valid, est, self._tracker.flow_deviation_lpm
        )
