"""One evaluation run: simulate its log, diagnose it, score every variant (a records.TrialResult).

The simulation is done once per log, and so is the fit of the models (Diagnoser.calibrate_windows: only
the detection thresholds depend on N_D); all diagnoses of the log share one front end
(Diagnoser.run_many), so a variant costs its own GLRT window and decisions, not another observer pass:

* **Full runs** (detector/isolation pairs of the spec, base N_D, Weibull thresholds): the Diagnoser's
  own events, scored on every metrics rule (detection, delay, type, position, magnitude, false alarms).
* **Detection variants** (detector × threshold method × P_FA): every Diagnoser run computes the t,
  Gaussian and univariate statistics side by side, so each detector's alarms are read from its
  statistic g(k) against its own calibrated threshold, with the event builder's own stretch rules
  (merge gap, confirmation): an event starts where such a stretch starts. This scores detection, delay
  and false alarms of every detector and threshold without a run per variant. It does not apply what
  only a full run knows (for example a floor on the isolated magnitude); the full runs' own events show
  the difference on the same logs (aggregate.consistency_table).
  For the univariate detector (one GLRT per parameter) the statistic is max_c g_c / h_c against 1.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from drilldiag.detection import thresholds
from drilldiag.detection.events import EventRules
from drilldiag.errors import CalibrationError, LogError
from drilldiag.evaluation import metrics
from drilldiag.evaluation.aggregate import ROC_FACTORS
from drilldiag.evaluation.records import (
    DetectionOutcome,
    DetectionResult,
    DetectionVariant,
    FullRun,
    FullRunResult,
    RocCounts,
    TrialResult,
)
from drilldiag.logs.log import Log
from drilldiag.logs.reader import read_log
from drilldiag.pipeline.account import monitored_fraction
from drilldiag.pipeline.results import Diagnosis, Event
from drilldiag.pipeline.settings import DiagnoserSettings
from drilldiag.simulate.scenario import Incident, NoiseSettings, Scenario
from drilldiag.vocabulary import DETECTION_STATISTICS

#: Choke set-point moves ramp over this time (the MPD operator types a new set-point; the controller
#: then follows at its own speed).
CHOKE_MOVE_RAMP_S = 10.0
#: The quantile of g over the calibration interval at which the extremal index θ is estimated: the
#: threshold itself is (nearly) never reached there, so θ is taken from the upper tail that is.
EXTREMAL_INDEX_QUANTILE = 0.99


def _breakpoints(start: float, changes: list[dict], value_key: str, ramp_of) -> tuple:
    points, level = [(0.0, start)], start
    for change in changes:
        t = change["time_s"]
        points += [(t, level), (t + ramp_of(change), change[value_key])]
        level = change[value_key]
    return tuple(points)


def scenario_for(run: dict) -> Scenario:
    """The simulator's Scenario for a run description (scenarios.py)."""
    op = run["operating_point"]
    incidents = ()
    if run["incident"] is not None:
        i = run["incident"]
        incidents = (
            Incident(
                type=i["type"],
                start_s=i["start_s"],
                end_s=i["end_s"],
                magnitude=i["magnitude"],
                position=i["position"],
                ramp_s=i["ramp_s"],
            ),
        )
    return Scenario(
        duration_s=run["duration_s"],
        pump_lpm=_breakpoints(op["pump_flow_lpm"], run["pump_changes"], "flow_lpm", lambda c: c["ramp_s"]),
        choke_setpoint_bar=_breakpoints(
            op["choke_pressure_bar"], run["choke_changes"], "set_point_bar", lambda c: CHOKE_MOVE_RAMP_S
        ),
        incidents=incidents,
        noise=NoiseSettings(scale=run["noise_scale"]),
        seed=run["seed"],
        calibration_s=run["calibration"][1],
        name=f"{run['kind']}-{run['seed']}",
    )


def log_from_frame(frame, name: str) -> Log:
    """A validated Log from a simulated frame, through the same reader a user's file goes through."""
    buffer = io.BytesIO()
    frame.to_parquet(buffer, index=False)
    return read_log(buffer.getvalue(), name=f"{name}.parquet")


def normalised_statistic(diagnosis: Diagnosis, calibration, detector: str, p_fa: float | None) -> np.ndarray:
    """g(k)/h for ``detector`` (alarm where > 1), NaN where monitoring is off.

    h is the calibration's threshold (its threshold method), or the Weibull threshold at ``p_fa``.
    """
    stats = diagnosis.statistics

    def limit(key: str) -> float:
        return calibration.thresholds[key] if p_fa is None else calibration.weibull[key].threshold(p_fa)

    if detector == "univariate":
        prefix = DETECTION_STATISTICS["univariate"] + "_"
        keys = [k for k in calibration.thresholds if k.startswith(prefix)]
        ratio = np.column_stack([stats[f"g_{k}"].to_numpy(dtype=float) / limit(k) for k in keys])
        all_nan = np.all(np.isnan(ratio), axis=1)
        r = np.where(all_nan, np.nan, np.nanmax(np.where(np.isnan(ratio), -np.inf, ratio), axis=1))
    else:
        key = DETECTION_STATISTICS[detector]
        r = stats[f"g_{key}"].to_numpy(dtype=float) / limit(key)
    r = r.copy()
    r[~np.asarray(diagnosis.monitoring, dtype=bool)] = np.nan
    return r


@dataclass(frozen=True)
class ScoringContext:
    """What every score of one log shares: its truth, sample times and rate, calibration interval and
    the spec's settle time."""

    truth: list[metrics.Incident]
    t: np.ndarray
    fs: float
    interval: tuple[float, float]
    settle_s: float

    def grace_s(self, window: int) -> float:
        return metrics.grace_period_s(window, self.fs, self.settle_s)


@dataclass(frozen=True)
class TraceScore:
    """What :func:`score_trace` reads from one normalised statistic (see records.DetectionResult)."""

    outcomes: tuple[DetectionOutcome, ...]
    false_alarms: metrics.FalseAlarmCount
    extremal_index: float
    roc: RocCounts | None

    def fields(self) -> tuple:
        """The values in the order records.DetectionResult takes them after its variant and predictions."""
        return self.outcomes, self.false_alarms, self.extremal_index, self.roc


def _roc_counts(r: np.ndarray, log: ScoringContext, grace_s: float, rules: EventRules) -> RocCounts:
    """Alarms outside the excluded intervals, and incidents detected, at each level of ROC_FACTORS."""
    t, truth, calibration = log.t, log.truth, log.interval
    levels = np.asarray(ROC_FACTORS)
    in_cal = (t >= calibration[0]) & (t <= calibration[1])
    r_test = r.copy()
    r_test[metrics.inside_any(t, metrics.excluded_intervals(truth, grace_s, calibration))] = np.nan
    r_incident = np.where(in_cal, np.nan, r)
    return RocCounts(
        h0_upcrossings=tuple(metrics.upcrossings(t, r_test, levels, rules).tolist()),
        detected=tuple(
            tuple(
                metrics.detected_at_levels(
                    t, r_incident, metrics.incident_window(i, grace_s), levels, rules
                ).tolist()
            )
            for i in truth
        ),
    )


def score_trace(r: np.ndarray, log: ScoringContext, grace_s: float, with_roc: bool) -> TraceScore:
    """Detection, delay and false alarms of a normalised statistic r = g/h (module docstring)."""
    t, truth, calibration = log.t, log.truth, log.interval
    rules = EventRules()
    starts = t[metrics.alarm_starts(t, r, 1.0, rules)]
    events = [Event("alarm", None, float(s), float(s), None, "") for s in starts]
    monitoring = np.isfinite(r)
    in_cal = (t >= calibration[0]) & (t <= calibration[1])
    r_cal = r[in_cal & monitoring]
    theta = float("nan")
    if r_cal.size:
        gap = max(1, round(rules.merge_gap_s / float(np.median(np.diff(t)))))
        theta = thresholds.extremal_index(r_cal, float(np.quantile(r_cal, EXTREMAL_INDEX_QUANTILE)), gap)
    outcomes = []
    for incident in truth:
        scored = metrics.score_incident(incident, events, grace_s)
        outcomes.append(DetectionOutcome(scored.detected, scored.delay_s))
    return TraceScore(
        outcomes=tuple(outcomes),
        false_alarms=metrics.count_false_alarms(events, truth, grace_s, t, monitoring, calibration),
        extremal_index=theta,
        roc=_roc_counts(r, log, grace_s, rules) if with_roc else None,
    )


def score_run(run: FullRun, diagnosis: Diagnosis, log: ScoringContext, grace_s: float) -> FullRunResult:
    """Every metrics rule on the Diagnoser's own events."""
    events, truth = diagnosis.events, log.truth
    return FullRunResult(
        run=run,
        events=tuple(events),
        outcomes=tuple(metrics.score_incident(i, events, grace_s) for i in truth),
        false_alarms=metrics.count_false_alarms(
            events, truth, grace_s, diagnosis.time_s, diagnosis.monitoring, log.interval
        ),
        monitored=monitored_fraction(diagnosis.rig_state, diagnosis.monitoring),
        circulating=monitored_fraction(diagnosis.rig_state),
    )


def simulate_and_score(run: dict) -> TrialResult:
    """Simulate, calibrate, diagnose and score one run description."""
    from drilldiag.pipeline.diagnoser import Diagnoser
    from drilldiag.simulate import simulate
    from drilldiag.well import load_well

    well = load_well()
    simulated = simulate(scenario_for(run), well=well)
    try:
        log = log_from_frame(simulated.frame, f"{run['kind']}-{run['seed']}")
    except LogError as exc:
        # A simulated log the reader rejects is a finding, not a reason to stop 170 runs: it is kept as
        # a notice (aggregate's notices table) and scores nothing.
        return TrialResult(sample_rate_hz=None, notices=(f"log rejected: {exc}",))
    truth = [metrics.Incident.from_dict(i) for i in simulated.truth["incidents"]]
    return diagnose_and_score(run, log, truth, lambda settings: Diagnoser(well, settings))


def execute(run: dict) -> dict:
    """The runner's worker function: :func:`simulate_and_score` as its result file stores it."""
    return simulate_and_score(run).to_dict()


def _weibull_calibrations(
    diagnoser: Callable[[DiagnoserSettings], Any],
    base: DiagnoserSettings,
    log: Log,
    interval: tuple[float, float],
    windows: list[int],
    notices: list[str],
) -> dict:
    """Weibull calibration per N_D, all windows at once; one window's failure noted, the others kept."""
    try:
        return dict(zip(windows, diagnoser(base).calibrate_windows(log, interval, windows), strict=True))
    except CalibrationError:
        # One window's thresholds may fail where the others fit: calibrate them one at a time.
        weibull = {}
        for window in windows:
            try:
                weibull[window] = diagnoser(base).calibrate_windows(log, interval, [window])[0]
            except CalibrationError as exc:
                notices.append(f"N_D={window}, weibull thresholds: {exc}")
        return weibull


def _rate_calibration(
    run: dict,
    diagnoser: Callable[[DiagnoserSettings], Any],
    base: DiagnoserSettings,
    log: Log,
    interval: tuple[float, float],
    notices: list[str],
):
    """The rate-targeted calibration at the base N_D, or None when the spec or the data do not give it."""
    if "rate" not in run["threshold_methods"]:
        return None
    try:
        return diagnoser(replace(base, threshold_method="rate")).calibrate(log, interval)
    except CalibrationError as exc:
        notices.append(f"N_D={base.window_detection}, rate thresholds: {exc}")
        return None


def _detection_variants(run: dict, window: int, calibrations: dict) -> list[tuple[DetectionVariant, Any]]:
    """Detector × threshold method (× P_FA for Weibull thresholds) at one N_D, with each one's calibration."""
    return [
        (DetectionVariant(detector, method, window, p_fa), calibration)
        for detector in run["detectors"]
        for method, calibration in calibrations.items()
        for p_fa in (run["p_fas"] if method == "weibull" else [None])
    ]


def _score_variant(
    variant: DetectionVariant, calibration, diagnosis: Diagnosis, base: DiagnoserSettings, log: ScoringContext
) -> DetectionResult:
    """Score one detection variant's statistic; the base point (base N_D and P_FA) gets ROC counts."""
    r = normalised_statistic(diagnosis, calibration, variant.detector, variant.p_fa)
    is_base = variant.window == base.window_detection and (
        variant.method == "rate" or variant.p_fa == base.p_fa_detection
    )
    scored = score_trace(
        r, log, log.grace_s(variant.window), with_roc=is_base and variant.method == "weibull"
    )
    if variant.method == "rate":
        predicted_paper = predicted_clustered = base.target_false_alarms_per_hour
    else:
        predicted_paper = metrics.predicted_rate_paper(variant.p_fa, log.fs, variant.window)
        predicted_clustered = metrics.predicted_rate_clustered(variant.p_fa, log.fs, scored.extremal_index)
    return DetectionResult(variant, is_base, predicted_paper, predicted_clustered, *scored.fields())


def diagnose_and_score(
    run: dict, log: Log, truth: list[metrics.Incident], diagnoser: Callable[[DiagnoserSettings], Any]
) -> TrialResult:
    """Calibrate, diagnose and score a log as the module docstring says.

    ``diagnoser(settings)`` returns an object with the Diagnoser's ``calibrate``, ``calibrate_windows`` and
    ``run_many``: the log is calibrated once for every window (the models do not depend on N_D) and all
    its diagnoses share one front end.
    """
    interval = (float(run["calibration"][0]), float(run["calibration"][1]))
    context = ScoringContext(truth, log.time_s, 1.0 / log.sample_period_s, interval, run["settle_s"])
    base = DiagnoserSettings(**run["settings"])
    notices: list[str] = []
    weibull = _weibull_calibrations(diagnoser, base, log, interval, list(run["windows"]), notices)
    if base.window_detection not in weibull:
        return TrialResult(context.fs, tuple(truth), notices=tuple(notices))
    rate = _rate_calibration(run, diagnoser, base, log, interval, notices)
    full = [FullRun(*r) for r in run["runs"]]
    others = [w for w in weibull if w != base.window_detection]
    pairs = [
        (weibull[base.window_detection], replace(base, detector=f.detector, isolation=f.isolation))
        for f in full
    ]
    pairs += [(weibull[w], weibull[w].settings) for w in others]
    diagnoses = diagnoser(base).run_many(log, pairs)
    by_window = {
        base.window_detection: diagnoses[0],
        **dict(zip(others, diagnoses[len(full) :], strict=True)),
    }
    base_grace = context.grace_s(base.window_detection)
    runs = tuple(
        score_run(f, diagnosis, context, base_grace) for f, diagnosis in zip(full, diagnoses, strict=False)
    )
    detection = []
    for window, diagnosis in by_window.items():
        calibrations = {"weibull": weibull[window]}
        if window == base.window_detection and rate is not None:
            calibrations["rate"] = rate
        for variant, calibration in _detection_variants(run, window, calibrations):
            detection.append(_score_variant(variant, calibration, diagnosis, base, context))
    return TrialResult(context.fs, tuple(truth), runs, tuple(detection), tuple(notices))
