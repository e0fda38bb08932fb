"""Live monitoring: the Diagnoser one sample at a time, with the batch numbers.

``DiagnosisStream.push(sample)`` runs every stage of :mod:`drilldiag.pipeline.diagnoser` on one sample
(a mapping of canonical column names) and returns a :class:`StreamStep`. Memory is bounded by the
longest GLRT window for the detectors; the per-sample alarm arrays that events are built from grow by a
few bytes per sample (``events`` rebuilds the event list from them with the batch rules).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from drilldiag.detection import glrt
from drilldiag.detection.events import EventRules, ReportingFloors, build_events
from drilldiag.estimation.observer import AdaptiveObserver
from drilldiag.logs import columns
from drilldiag.pipeline import rigstate
from drilldiag.pipeline.diagnoser import (
    DETECTION_CHANNELS,
    Calibration,
    _Judge,
    _raw_row,
)
from drilldiag.pipeline.reference import ReferenceTracker
from drilldiag.pipeline.results import Event
from drilldiag.well import WellConfig


@dataclass(frozen=True)
class StreamStep:
    """One sample's outcome: statistics, alarm, isolated type ("" none), position (0 none), magnitude."""

    time_s: float
    rig_state: str
    g_detection: float
    g_localization: float
    alarm: bool
    incident: str
    position: int
    magnitude: float


class DiagnosisStream:
    """Push samples in time order; a time gap longer than two sample periods restarts the observer."""

    def __init__(
        self,
        well: WellConfig,
        calibration: Calibration,
        rules: EventRules | None = None,
        floors: ReportingFloors | None = None,
    ) -> None:
        self.well, self.cal = well, calibration
        self.rules = rules or EventRules()
        s = calibration.settings
        n_d = len(DETECTION_CHANNELS)
        self._n_d = n_d
        self._judge = _Judge(well, calibration, floors or ReportingFloors())
        self._observer = AdaptiveObserver(well, calibration.observer_settings, calibration.friction)
        self._rig = rigstate.RigStateMachine(calibration.rig, calibration.sample_period_s)
        self._tracker = ReferenceTracker(
            calibration.reference, calibration.reference_settings, calibration.sample_period_s
        )
        self._white_d = calibration.whitening_detection.stream()
        self._white_i = calibration.whitening_localization.stream()
        t_d, t_i = calibration.t_detection, calibration.t_localization
        g_d, g_i = calibration.gauss_detection, calibration.gauss_localization
        nd, ni, m = s.window_detection, s.window_localization, s.min_window
        self._glrts = {
            "det_t": glrt.TGlrtStream(t_d.mu, t_d.S, t_d.nu, nd, m),
            "det_gauss": glrt.GaussianGlrtStream(g_d.mean, g_d.cov, nd, m),
            "det_uni": glrt.UnivariateGlrtStream(g_d.mean, np.diag(g_d.cov), nd, m),
            "loc_t": glrt.TGlrtStream(t_i.mu, t_i.S, t_i.nu, ni, m),
            "loc_gauss": glrt.GaussianGlrtStream(g_i.mean, g_i.cov, ni, m),
        }
        tail = self._judge.tail_length
        self._residual: deque[np.ndarray] = deque(maxlen=tail)
        self._whitened: deque[np.ndarray] = deque(maxlen=tail)
        self._last_t = math.nan
        self._was_valid = False
        self._time: list[float] = []
        self._alarm: list[bool] = []
        self._kind: list[str] = []
        self._position: list[int] = []
        self._magnitude: list[float] = []

    def push(self, sample: Mapping[str, float]) -> StreamStep:
        t = float(sample[columns.TIME])
        dt = self.cal.sample_period_s
        if math.isfinite(self._last_t) and t - self._last_t > 2.0 * dt:
            self._observer.reset()
        self._last_t = t
        est = self._observer.step(sample)
        raw = _raw_row(est, self.well.n_annulus)
        q_p = float(sample[columns.PUMP_FLOW])
        ok = bool(est["adapting"]) and bool(np.all(np.isfinite(raw)))
        state = self._rig.push(q_p, ok, float(sample.get(columns.BACKPRESSURE_PUMP_FLOW, 0.0)))
        x = self._tracker.push(raw, q_p, state)
        valid = bool(np.all(np.isfinite(x)))
        if valid and not self._was_valid:
            # A new monitored stretch: the batch form whitens each finite run with a fresh warm start.
            self._white_d.reset()
            self._white_i.reset()
        self._was_valid = valid
        n_d = self._n_d
        w = np.concatenate([self._white_d.push(x[:n_d]), self._white_i.push(x[n_d:])])
        at_k, lengths = {}, {}
        for name, det in self._glrts.items():
            source = w if name in ("det_t", "loc_t") else x
            part = source[:n_d] if name.startswith("det") else source[n_d:]
            g, start = det.push(part, valid)
            at_k[name] = g
            start = np.asarray(start)
            lengths[name] = np.where(start >= 0, len(self._time) - start + 1, 0)
        if not (valid and self._judge.alarmed_at(at_k)):
            # Localization is subject to prior detection: the batch form computes it only while alarmed.
            at_k["loc_t"] = at_k["loc_gauss"] = np.nan
        self._residual.append(x)
        self._whitened.append(w)
        alarm, kind, position, magnitude = self._judge.decide(
            at_k, lengths, np.array(self._residual), np.array(self._whitened), q_p, self._tracker.noise, valid
        )
        self._time.append(t)
        self._alarm.append(alarm)
        self._kind.append(kind)
        self._position.append(position)
        self._magnitude.append(magnitude)
        # The univariate detector has no single statistic: report the t statistic beside it.
        det = "det_gauss" if self.cal.settings.detector == "gaussian" else "det_t"
        loc = self._judge.localization_name
        return StreamStep(t, state, float(at_k[det]), float(at_k[loc]), alarm, kind, position, magnitude)

    @property
    def events(self) -> tuple[Event, ...]:
        """Events so far (the last may still be open), by the batch rules."""
        return build_events(
            np.array(self._alarm, dtype=bool),
            np.array(self._time),
            np.array(self._kind, dtype=object),
            np.array(self._position, dtype=int),
            np.array(self._magnitude, dtype=float),
            self.rules,
        )
