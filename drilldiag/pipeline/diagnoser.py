"""The Diagnoser: calibrate on an incident-free interval, then diagnose a log, in batch or streaming.

Stages (each causal, in this order, for every sample k), one module each:

1-4. observer (eq. 5-7), rig state, residuals against the H0 reference, whitening
     (:mod:`.front_end`, with :mod:`.rigstate` and :mod:`.reference`);
5.   GLRTs: multivariate t on whitened Θ_D (detection, window N_D) and Θ_I (localization, N_I), with the
     Gaussian baselines on the non-whitened residuals (:mod:`.statistics`);
6.   thresholds from the H0 statistics (Weibull at P_FA, eq. 23-25 corrected, or a target rate per hour),
     fitted with the models by :mod:`.calibration`;
7.   isolation of type (eq. 16-19, or the likelihood rule), position (eq. 20-22) and magnitude at alarm
     samples (:mod:`.decision`); through pump ramps, settling and re-referencing, where the GLRTs are
     off, the flow balance alone (:mod:`.flow_balance`); with the pumps off (connections), the volume
     balance against the shut choke (:mod:`.connections`);
8.   events (:mod:`drilldiag.detection.events`).

A batch run does stages 3-5 chunk by chunk (:mod:`.chunked`: the residual and whitened traces of a long
log are never held whole; the numbers are those of one chunk), and the decisions too; with a samples
file it keeps its per-sample results on disk (:mod:`.stored`). This module only orchestrates them:
:meth:`Diagnoser.run_many` shares the work that several runs have in common, and
:meth:`Diagnoser.stream` hands the same stage objects to :class:`.stream.DiagnosisStream`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import pandas as pd

from drilldiag.detection.arrivals import annulus_friction_at_arrivals, arrival_residuals
from drilldiag.detection.events import EventRules, ReportingFloors, build_events
from drilldiag.estimation.observer import ObserverSettings
from drilldiag.logs import columns
from drilldiag.logs.layout import keep_first_sensors
from drilldiag.logs.log import Log
from drilldiag.pipeline import rigstate
from drilldiag.pipeline.account import monitoring_note, unreported_note
from drilldiag.pipeline.calibration import Calibration, calibrate_windows, check_layout, with_run_settings
from drilldiag.pipeline.chunked import CHUNK_ROWS, ChunkedRun, Glrts, Watch, run_in_chunks
from drilldiag.pipeline.connections import ConnectionSettings, check_connections
from drilldiag.pipeline.decision import DecisionTrace, Judge, decide_samples
from drilldiag.pipeline.flow_balance import FlowBalanceSettings, check_flow_balance, combined
from drilldiag.pipeline.front_end import FrontEndTrace
from drilldiag.pipeline.progress import Progress, ProgressCallback
from drilldiag.pipeline.reduced import LayoutRun, continue_on_reduced_layouts
from drilldiag.pipeline.reference import ReferenceSettings
from drilldiag.pipeline.results import Diagnosis, compact_names
from drilldiag.pipeline.settings import DiagnoserSettings
from drilldiag.pipeline.statistics import detection_glrts, localization_glrts
from drilldiag.pipeline.stored import Scratch, mapped_samples, save_samples
from drilldiag.pipeline.stream import DiagnosisStream
from drilldiag.pipeline.well_fit import check_well_fit
from drilldiag.sensors import SensorCheck, check_sensors, repaired
from drilldiag.sensors.roles import detection_fed, localization_only
from drilldiag.well import WellConfig


class Diagnoser:
    """``calibrate(log, (start_s, end_s))`` then ``run(log, calibration)`` or ``stream(calibration)``."""

    def __init__(
        self,
        well: WellConfig,
        settings: DiagnoserSettings | None = None,
        observer_settings: ObserverSettings | None = None,
        rig_settings: rigstate.RigStateSettings | None = None,
        reference_settings: ReferenceSettings | None = None,
        event_rules: EventRules | None = None,
        floors: ReportingFloors | None = None,
        flow_balance: FlowBalanceSettings | None = None,
        connections: ConnectionSettings | None = None,
        chunk_rows: int = CHUNK_ROWS,
    ) -> None:
        self.well = well
        self.settings = settings or DiagnoserSettings()
        self.observer_settings = observer_settings or ObserverSettings()
        self.rig_settings = rig_settings or rigstate.RigStateSettings()
        self.reference_settings = reference_settings or ReferenceSettings()
        self.event_rules = event_rules or EventRules()
        self.floors = floors or ReportingFloors()
        self.flow_balance = flow_balance or FlowBalanceSettings()
        self.connections = connections or ConnectionSettings()
        # Rows a batch run tracks, whitens and traces at a time (:mod:`.chunked`): no number depends on it.
        self.chunk_rows = chunk_rows

    # ------------------------------------------------------------------------------------ calibration
    def calibrate(self, log: Log, interval: tuple[float, float]) -> Calibration:
        """Fit friction model, reference, whitening, t-laws and thresholds on the H0 interval."""
        return self.calibrate_windows(log, interval, (self.settings.window_detection,))[0]

    def calibrate_windows(
        self, log: Log, interval: tuple[float, float], windows: Sequence[int]
    ) -> tuple[Calibration, ...]:
        """:meth:`calibrate` for several detection windows N_D at once, one Calibration per window.

        Only the detection thresholds depend on N_D: the models are fitted once and shared (the very
        same objects), so that :meth:`run_many` also computes their front end once. This is what
        choosing N_D costs (evaluation, detectability).
        """
        sampled, well = self._at_log_rate(log)
        return calibrate_windows(
            well,
            sampled,
            interval,
            windows,
            self.settings,
            self.observer_settings,
            self.rig_settings,
            self.reference_settings,
            self._pulsed_pwd(log, sampled),
        )

    # ---------------------------------------------------------------------------------------- batch
    def run(
        self,
        log: Log,
        calibration: Calibration,
        progress: ProgressCallback | None = None,
        samples_file: str | Path | None = None,
    ) -> Diagnosis:
        """Diagnose a whole log (vectorised where the stages allow; same numbers as :meth:`stream`).
        ``progress(fraction, stage)``: told how far the run has gone (:mod:`.progress`).
        ``samples_file``: write the per-sample results there (:mod:`.stored`, an Arrow IPC file), and
        hold its working arrays in a temporary folder beside it; the Diagnosis then reads its per-sample
        arrays from that file, memory-mapped. Without it everything is held in memory."""
        files = None if samples_file is None else [samples_file]
        return self.run_many(log, [(calibration, self.settings)], progress, files)[0]

    def run_many(
        self,
        log: Log,
        runs: Sequence[tuple[Calibration, DiagnoserSettings]],
        progress: ProgressCallback | None = None,
        samples_files: Sequence[str | Path] | None = None,
    ) -> list[Diagnosis]:
        """:meth:`run` for several (calibration, settings) pairs on one log; each Diagnosis is the one its
        own run gives.

        Work that is the same is done once: the front end (stages 1-4) for calibrations that share their
        fitted models (one :meth:`calibrate_windows` call), the detection GLRTs per window N_D, and the
        localization GLRTs over the union of the runs' alarms (each run keeps them only where it alarms).
        Diagnoses that share a front end share its ``estimates`` frame (read-only by convention).
        ``samples_files``: one per run, see :meth:`run`.
        """
        if samples_files is not None and len(samples_files) != len(runs):
            raise ValueError(f"{len(samples_files)} samples files for {len(runs)} runs")
        scratch = Scratch(None if samples_files is None else Path(samples_files[0]).parent)
        try:
            return self._run_many(log, runs, progress, samples_files, scratch)
        finally:
            scratch.close()

    def _run_many(
        self,
        log: Log,
        runs: Sequence[tuple[Calibration, DiagnoserSettings]],
        progress: ProgressCallback | None,
        samples_files: Sequence[str | Path] | None,
        scratch: Scratch,
    ) -> list[Diagnosis]:
        cals = [with_run_settings(cal, settings) for cal, settings in runs]
        # The sensor rules see every channel (a silent mud-pulse PWD is reported); the stages read the
        # channels sampled at the log's rate.
        every_channel = log
        log, well = self._at_log_rate(log)
        out, told = [], Progress(progress)
        decided = self._decide_many(log, cals, well, every_channel, told, scratch)
        for i, (cal, run) in enumerate(zip(cals, decided, strict=True)):
            decisions, state, alarmed, watched, notes = (
                run.decisions,
                run.fe.state,
                run.alarmed,
                run.watched,
                (),
            )
            if run.check.masks:
                # A fault of p_d or p_a,1 mutes the full layout: the layout without it goes on.
                go = continue_on_reduced_layouts(self, log, cal, run)
                decisions, state, alarmed, watched, notes = (
                    go.decisions,
                    go.state,
                    go.alarmed,
                    go.watched,
                    go.notes,
                )
                # A faulty p_a,i (i >= 2) feeds only Θ_I: detection goes on, without a position.
                unlocated = run.check.muting(localization_only(log))
                decisions = replace(
                    decisions,
                    position=np.where(unlocated, 0, decisions.position),
                    position_margin=np.where(unlocated, np.nan, decisions.position_margin),
                )
            diagnosis = _diagnosis(
                log, run.fe, run.stats, cal, decisions, state, watched, self.event_rules, self.floors
            )
            diagnosis = replace(diagnosis, sensor_faults=run.check.faults(log.time_s))
            kept = None
            if samples_files is not None:
                samples, kept = mapped_samples(save_samples(diagnosis, samples_files[i], scratch.release))
                diagnosis = replace(diagnosis, **samples)
            out.append(self._with_account(log, well, cal, diagnosis, alarmed, notes))
            if kept is not None:
                kept.release()
        told.done()
        return out

    def _decide_many(
        self,
        log: Log,
        cals: Sequence[Calibration],
        well: WellConfig,
        sensed: Log | None = None,
        told: Progress | None = None,
        scratch: Scratch | None = None,
    ) -> list[LayoutRun]:
        """Stages 1-7 of :meth:`run_many` for calibrations already carrying their run settings, on a log of
        channels sampled at its rate and the well of those channels (:meth:`_at_log_rate`); ``sensed``:
        the log whose every channel the sensor rules check (``log`` itself by default); ``scratch``:
        where the full-length working arrays are held (:mod:`.stored`, in memory by default)."""
        scratch = scratch or Scratch()
        told = told or Progress()
        for cal in cals:
            check_layout(log, cal)
        judges = [Judge(well, cal, self.floors, self.event_rules.merge_gap_s) for cal in cals]
        # Calibrations that share their fitted models share one front end, and the GLRT traces they share.
        groups: dict[tuple, list[int]] = {}
        for i, cal in enumerate(cals):
            groups.setdefault(_models_key(cal), []).append(i)
        chunked: dict[tuple, ChunkedRun] = {}
        sensors: dict[tuple, SensorCheck] = {}
        for key, members in groups.items():
            first = cals[members[0]]
            told.stage("checking the sensors")
            check = check_sensors(sensed or log, first.sensor_noise, first.rig.min_flow_lpm)
            sensors[key] = check
            muted = check.muting(detection_fed(log)) if check.masks else None
            detection, localization = _glrts([cals[i] for i in members])
            watches = [
                Watch(
                    _detection_key(cals[i]),
                    _localization_key(cals[i]),
                    judges[i].detector_alarm,
                    judges[i].tail_length,
                )
                for i in members
            ]
            chunked[key] = run_in_chunks(
                well,
                repaired(log, check),
                first.front_end_models,
                detection,
                localization,
                watches,
                self.chunk_rows,
                muted,
                told,
                scratch,
            )
        alarms = [None] * len(cals)
        for key, members in groups.items():
            for i, alarm in zip(members, chunked[key].alarms, strict=True):
                alarms[i] = alarm
        told.stage("decisions")
        glrt_decisions = []
        for cal, judge, alarmed in zip(cals, judges, alarms, strict=True):
            run = chunked[_models_key(cal)]
            det_g, det_start = run.detection[_detection_key(cal)]
            loc_g, loc_start = run.localization[_localization_key(cal)]
            # Computed where this run alarms only: already NaN elsewhere.
            if run.wanted[_localization_key(cal)] is alarmed:
                stats, starts = {**det_g, **loc_g}, {**det_start, **loc_start}
            else:
                stats = {**det_g, **{k: np.where(alarmed, g, np.nan) for k, g in loc_g.items()}}
                starts = {**det_start, **{k: np.where(alarmed, st, -1) for k, st in loc_start.items()}}
            fe = run.fe
            pwd = _pwd_residual(cal, sensed or log, log, fe)
            decisions = _decide_in_chunks(judge, fe, stats, starts, alarmed, pwd, self.chunk_rows, scratch)
            glrt_decisions.append((stats, decisions))
        # What follows reads the estimates and the rig state only: the kept residual and whitened rows go
        # before the flow balance, the connection check and the Diagnosis build their arrays.
        told.stage("events")
        front = {key: run.fe.decided() for key, run in chunked.items()}
        chunked.clear()
        del run, fe
        out = []
        for cal, alarmed in zip(cals, alarms, strict=True):
            stats, decisions = glrt_decisions.pop(0)  # not held beside what it is combined into
            fe = front[_models_key(cal)]
            balance, watched = check_flow_balance(
                fe.flow_deviation, fe.q_p, fe.state, self.flow_balance, log.sample_period_s
            )
            decisions = combined(decisions, balance)
            # With the pumps off (connections) the volume balance against the shut choke watches.
            connection, stopped_watch = check_connections(log, fe.state, well, self.connections)
            decisions = combined(decisions, connection)
            watched = watched | stopped_watch  # detection on with the pumps off: account.py reports it apart
            out.append(LayoutRun(fe, stats, decisions, alarmed, sensors[_models_key(cal)], watched))
        return out

    def _at_log_rate(self, log: Log) -> tuple[Log, WellConfig]:
        """The log's channels sampled at its rate (:meth:`Log.at_log_rate`) and the well without the
        annulus sensors that this left out. Only those: a log that lacks annulus columns the well has is
        not trimmed to fit, so that the layout check names both (docs/contracts.md §5)."""
        sampled = log.at_log_rate()
        return sampled, self._well_with(self.well.n_annulus - (log.n_annulus - sampled.n_annulus))

    def _pulsed_pwd(self, log: Log, sampled: Log) -> tuple[str, np.ndarray, float] | None:
        """A mud-pulse p_a1 that the at-log-rate log ``sampled`` leaves with no annulus pressure: its
        column, values and the well's G_a for it (the arrival model's inputs,
        :func:`~drilldiag.pipeline.calibration.calibrate_windows`); None otherwise."""
        p_a1 = columns.annulus_pressure(1)
        if sampled.n_annulus or p_a1 not in log.pulsed:
            return None
        return p_a1, log.column(p_a1), self._well_with(1).G_a_bar

    def _well_with(self, n_annulus: int) -> WellConfig:
        """The well with only its first ``n_annulus`` annulus sensors (itself when it has no more)."""
        return self.well if n_annulus == self.well.n_annulus else keep_first_sensors(self.well, n_annulus)

    def _with_account(
        self,
        log: Log,
        well: WellConfig,
        cal: Calibration,
        diagnosis: Diagnosis,
        exceeds: np.ndarray,
        fault_notes: tuple[str, ...] = (),
    ) -> Diagnosis:
        """The diagnosis with its notes (:mod:`.account`, then ``fault_notes``: what ran during each sensor
        fault) and the well-fit warnings (:mod:`.well_fit`); ``exceeds``: where the chosen detector was
        above its threshold (:meth:`Judge.detector_alarm`)."""
        d = diagnosis
        notes = (
            monitoring_note(d.time_s, d.rig_state, d.monitoring),
            unreported_note(
                d.time_s,
                exceeds,
                d.monitoring,
                d.alarm,
                d.events,
                cal.settings.detector,
                self.event_rules.confirm_s,
            ),
        )
        start, end = cal.interval
        # The GLRTs' samples (not those the flow balance alone watched): the observer's steady estimates.
        h0 = (d.rig_state == rigstate.CIRCULATING) & (d.time_s >= start) & (d.time_s <= end)
        flows = (log.column(columns.PUMP_FLOW), log.column(columns.BACKPRESSURE_PUMP_FLOW))
        fit = check_well_fit(well, d.estimates, flows, h0, self.observer_settings.theta_floor_bar)
        # The calibration's own warnings first (an H0 interval that is not one steady condition).
        warnings = (*(f"{log.source}: {n}" for n in cal.notices), *fit.warnings())
        return replace(d, notes=(*(n for n in notes if n), *fault_notes), warnings=warnings)

    def stream(self, calibration: Calibration) -> DiagnosisStream:
        """A :class:`~drilldiag.pipeline.stream.DiagnosisStream` for live monitoring."""
        well = self._well_with(calibration.sensor_layout.n_annulus)
        settings = with_run_settings(calibration, self.settings)
        return DiagnosisStream(
            well, settings, self.event_rules, self.floors, self.flow_balance, self.connections
        )


def _pwd_residual(cal: Calibration, sensed: Log, log: Log, fe: FrontEndTrace) -> np.ndarray | None:
    """The residuals of the calibration's mud-pulse p_a1 on its arrivals (drilldiag.detection.arrivals),
    from the surface observer's bit flow; None without an arrival model."""
    model = cal.arrivals
    if model is None or model.channel not in sensed.frame.columns:
        return None
    p_a1 = sensed.column(model.channel)
    q_bit = fe.estimates["q_bit_hat"].to_numpy(dtype=float)
    f_q = annulus_friction_at_arrivals(p_a1, q_bit, cal.friction.annulus.scalar())
    return arrival_residuals(model, p_a1, log.column(columns.CHOKE_PRESSURE), f_q)


def _decide_in_chunks(
    judge: Judge,
    fe: FrontEndTrace,
    stats: dict[str, np.ndarray],
    starts: dict[str, np.ndarray],
    alarmed: np.ndarray,
    pwd_residual: np.ndarray | None,
    chunk_rows: int,
    scratch: Scratch,
) -> DecisionTrace:
    """:func:`~.decision.decide_samples` ``chunk_rows`` rows at a time, the judge carried from one to the
    next (the same trace as one call), the scratch pages each chunk's decisions read released after it:
    gathering a long log's alarmed samples at once had held every page of its traces and starts."""
    n = len(alarmed)
    parts = []
    for a in range(0, max(n, 1), chunk_rows):
        rows = (a, min(a + chunk_rows, n))
        parts.append(decide_samples(judge, fe, stats, starts, alarmed, pwd_residual, rows))
        scratch.release()
    arrays = ("alarm", "incident", "position", "magnitude", "position_margin")
    joined = {name: np.concatenate([getattr(p, name) for p in parts]) for name in arrays}
    alternatives = tuple(a for p in parts for a in p.alternatives)
    return DecisionTrace(**joined, alternatives=alternatives)


def _glrts(cals: Sequence[Calibration]) -> tuple[dict[tuple, Glrts], dict[tuple, Glrts]]:
    """The detection and localization GLRTs that calibrations sharing one front end trace, each set once
    by its key (:func:`_detection_key`, :func:`_localization_key`)."""
    n_d = len(cals[0].sensor_layout.detection_channels)
    detection, localization = {}, {}
    for cal in cals:
        s = cal.settings
        if _detection_key(cal) not in detection:
            statistics = detection_glrts(cal.t_detection, cal.gauss_detection)
            window = s.window_detection
            detection[_detection_key(cal)] = Glrts(statistics, slice(0, n_d), window, s.min_window)
        if _localization_key(cal) not in localization:
            # Subject to prior detection (paper, Sec. 8): computed only where some run alarms.
            statistics = localization_glrts(cal.t_localization, cal.gauss_localization)
            window = s.window_localization
            localization[_localization_key(cal)] = Glrts(statistics, slice(n_d, None), window, s.min_window)
    return detection, localization


def _models_key(cal: Calibration) -> tuple:
    """What the front end depends on; the fitted models by identity (shared by calibrate_windows)."""
    parts = (cal.friction, cal.reference, cal.whitening_detection, cal.whitening_localization)
    parts += (cal.sensor_noise,)
    return (*map(id, parts), cal.observer_settings, cal.rig, cal.reference_settings)


def _detection_key(cal: Calibration) -> tuple:
    s = cal.settings
    return (_models_key(cal), id(cal.t_detection), id(cal.gauss_detection), s.window_detection, s.min_window)


def _localization_key(cal: Calibration) -> tuple:
    s = cal.settings
    return (
        _models_key(cal),
        id(cal.t_localization),
        id(cal.gauss_localization),
        s.window_localization,
        s.min_window,
    )


def _diagnosis(
    log: Log,
    fe: FrontEndTrace,
    stats: dict[str, np.ndarray],
    cal: Calibration,
    decisions: DecisionTrace,
    state: np.ndarray,
    balance_watched: np.ndarray,
    rules: EventRules,
    floors: ReportingFloors,
) -> Diagnosis:
    """``state``: the rig state of each sample (the front end's, or spliced with a reduced layout's);
    ``balance_watched``: where the flow balance (:mod:`.flow_balance`) watched for the muted GLRTs, and
    the connection check (:mod:`.connections`) with the pumps off."""
    d = decisions
    events = build_events(
        d.alarm, log.time_s, d.incident, d.position, d.magnitude, rules, d.alternatives, d.position_margin
    )
    # copy=False: the frame holds the traces themselves, not a second day's worth of them.
    statistics = pd.DataFrame(
        {
            "g_det_t": stats["det_t"],
            "g_det_gauss": stats["det_gauss"],
            "g_loc_t": stats["loc_t"],
            "g_loc_gauss": stats["loc_gauss"],
            **{
                f"g_det_uni_{c}": stats["det_uni"][:, i]
                for i, c in enumerate(cal.sensor_layout.detection_channels)
            },
        },
        copy=False,
    )
    return Diagnosis(
        time_s=log.time_s,
        estimates=fe.estimates,
        statistics=statistics,
        thresholds=dict(cal.thresholds),
        alarm=d.alarm,
        isolated_type=compact_names(d.incident),
        position=d.position,
        monitoring=(state == rigstate.CIRCULATING) | balance_watched,
        rig_state=compact_names(state),
        events=events,
        settings={**cal.settings.to_dict(), "event_rules": asdict(rules), "reporting_floors": asdict(floors)},
    )
