"""Live monitoring: the Diagnoser one sample at a time, with the batch numbers.

``DiagnosisStream.push(sample)`` runs on one sample (a mapping of canonical column names) the stage
objects the batch :class:`~drilldiag.pipeline.diagnoser.Diagnoser` runs over a log — the front end, the
statistics and the judge — and returns a :class:`StreamStep`. Memory is bounded by the longest GLRT
window for the detectors; the per-sample alarm arrays that events are built from grow by a few bytes per
sample (``events`` rebuilds the event list from them with the batch rules).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np

from drilldiag.detection.events import Event, EventRules, ReportingFloors, build_events
from drilldiag.logs import columns
from drilldiag.pipeline.calibration import Calibration
from drilldiag.pipeline.connections import ConnectionCheck, ConnectionSettings, WellCompliance
from drilldiag.pipeline.decision import Judge
from drilldiag.pipeline.flow_balance import FlowBalanceCheck, FlowBalanceSettings
from drilldiag.pipeline.front_end import FrontEndStream
from drilldiag.pipeline.statistics import (
    StatisticsStream,
    detection_glrts,
    localization_glrts,
    window_lengths,
)
from drilldiag.sensors import SensorFault
from drilldiag.sensors.live import SensorStream
from drilldiag.sensors.roles import loses_position, mutes_detection
from drilldiag.well import WellConfig


@dataclass(frozen=True)
class StreamStep:
    """One sample's outcome: statistics, alarm, isolated type ("" none), position (0 none), magnitude,
    and the observer's estimates (the columns of ``Diagnosis.estimates``)."""

    time_s: float
    rig_state: str
    g_detection: float
    g_localization: float
    alarm: bool
    incident: str
    position: int
    magnitude: float
    estimates: Mapping[str, float]
    sensor_faults: frozenset[tuple[str, str]] = frozenset()  # (channel, kind) flagged at this sample


class DiagnosisStream:
    """Push samples in time order; a time gap longer than two sample periods restarts the observer."""

    def __init__(
        self,
        well: WellConfig,
        calibration: Calibration,
        rules: EventRules | None = None,
        floors: ReportingFloors | None = None,
        flow_balance: FlowBalanceSettings | None = None,
        connections: ConnectionSettings | None = None,
    ) -> None:
        self.well, self.cal = well, calibration
        self.rules = rules or EventRules()
        s = calibration.settings
        self._judge = Judge(well, calibration, floors or ReportingFloors(), self.rules.merge_gap_s)
        self._front = FrontEndStream(well, calibration.front_end_models, calibration.sample_period_s)
        self._balance = FlowBalanceCheck(flow_balance or FlowBalanceSettings(), calibration.sample_period_s)
        layout = calibration.sensor_layout
        self._connection = ConnectionCheck(
            connections or ConnectionSettings(),
            WellCompliance.of(well, layout.bit_pressure, layout.n_annulus),
            calibration.sample_period_s,
        )
        self._statistics = StatisticsStream(
            detection_glrts(calibration.t_detection, calibration.gauss_detection),
            localization_glrts(calibration.t_localization, calibration.gauss_localization),
            s.window_detection,
            s.window_localization,
            s.min_window,
            len(calibration.sensor_layout.detection_channels),
        )
        # The statistics each step reports (keys of the calibration's thresholds); the univariate
        # detector has no single statistic: the t statistic is reported beside it.
        self.detection_name = "det_gauss" if s.detector == "gaussian" else "det_t"
        self.localization_name = self._judge.localization_name
        tail = self._judge.tail_length
        self._residual: deque[np.ndarray] = deque(maxlen=tail)
        self._whitened: deque[np.ndarray] = deque(maxlen=tail)
        # A mud-pulse p_a1's residuals on its arrivals (drilldiag.detection.arrivals), NaN between them.
        self._arrivals = calibration.arrivals
        self._annulus_friction = calibration.friction.annulus.scalar()
        self._pwd_residual: deque[float] = deque(maxlen=tail)
        self._time: list[float] = []
        self._alarm: list[bool] = []
        self._kind: list[str] = []
        self._position: list[int] = []
        self._magnitude: list[float] = []
        self._alternatives: list[tuple[str, ...]] = []
        self._margin: list[float] = []
        self._sensors = SensorStream(
            calibration.sensor_noise,
            layout.n_annulus,
            layout.bit_pressure,
            calibration.rig.min_flow_lpm,
            calibration.sample_period_s,
        )

    def push(self, sample: Mapping[str, float]) -> StreamStep:
        t = float(sample[columns.TIME])
        flagged = self._sensors.push(sample)
        fe = self._front.push(sample, mutes_detection(flagged, self.cal.sensor_layout))
        at_k, starts = self._statistics.push(fe.residual, fe.whitened, fe.valid)
        lengths = window_lengths(starts, len(self._time))
        if not (fe.valid and self._judge.alarmed_at(at_k)):
            # Localization is subject to prior detection: the batch form computes it only while alarmed.
            at_k["loc_t"] = at_k["loc_gauss"] = np.nan
        self._residual.append(fe.residual)
        self._whitened.append(fe.whitened)
        pwd = None
        if self._arrivals is not None:
            p_a1 = float(sample.get(self._arrivals.channel, np.nan))
            f_q = self._annulus_friction(float(fe.estimate["q_bit_hat"])) if np.isfinite(p_a1) else np.nan
            self._pwd_residual.append(
                self._arrivals.residual(p_a1, float(sample[columns.CHOKE_PRESSURE]), f_q)
            )
            pwd = np.array(self._pwd_residual)
        d = self._judge.decide(
            at_k,
            lengths,
            np.array(self._residual),
            np.array(self._whitened),
            fe.q_p,
            fe.noise,
            fe.valid,
            pwd,
        )
        balance = self._balance.push(fe.flow_deviation, fe.q_p, fe.state)
        if balance.alarm and not d.alarm:  # the GLRTs are off where the flow balance watches
            d = balance
        connection = self._connection.push(sample, fe.state)
        if connection.alarm and not d.alarm:  # and off with the pumps off, where this one watches
            d = connection
        if loses_position(flagged, self.cal.sensor_layout):
            d = replace(d, position=0, position_margin=np.nan)
        self._time.append(t)
        self._alarm.append(d.alarm)
        self._kind.append(d.incident)
        self._position.append(d.position)
        self._magnitude.append(d.magnitude)
        self._alternatives.append(d.alternatives)
        self._margin.append(d.position_margin)
        return StreamStep(
            t,
            fe.state,
            float(at_k[self.detection_name]),
            float(at_k[self.localization_name]),
            d.alarm,
            d.incident,
            d.position,
            d.magnitude,
            fe.estimate,
            flagged,
        )

    @property
    def sensor_faults(self) -> tuple[SensorFault, ...]:
        """The sensor faults flagged so far (drilldiag.sensors.live), as ``Diagnosis.sensor_faults``."""
        return self._sensors.faults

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
            self._alternatives,
            np.array(self._margin, dtype=float),
        )
