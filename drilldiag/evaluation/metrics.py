"""Scoring one diagnosed log against its ground truth: detections, delays, types, positions, false alarms.

The rules, in the order they are applied (docs/evaluation.md repeats them):

1. **Incident window.** Incident i occupies [start_s, end_s + grace_s]. The grace period covers the
   detection window N_D (the statistic still sees incident samples for N_D samples after the end) plus
   a settle time for the hydraulics to return to their H0 state; it is a spec setting.
2. **Detection.** An incident is detected when an event of *any* type starts inside its window. Events
   that started before the incident's start do not count for it (they are false alarms that happened to
   last into it).
3. **Delay** = start of the first matching event − incident start_s (the onset of its ramp).
4. **Type.** The first matching event's type is the diagnosed type (the first alarm the driller sees);
   the confusion matrix counts true type against it, with "missed" for undetected incidents.
5. **Position.** The position of the first matching event that carries one (localization may settle
   after detection); "not located" when none does. Scored only where the truth gives a position and
   the type is one whose position drilldiag localizes (lost circulation, washout, pack-off).
6. **Magnitude.** The first matching event of the *true* type with a magnitude in the truth's unit;
   absolute error = estimate − truth, relative error = absolute error / truth.
7. **False alarms.** Every event starting outside all incident windows and outside the calibration
   interval (in-sample by construction) is a false alarm.
8. **Monitored time** is the time with monitoring on (the Diagnoser suppresses detection during pump
   stops and re-referencing), outside every incident window and outside the calibration interval.
   False alarms per hour = false alarms / monitored hours, pooled over logs (a ratio of sums).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass

import numpy as np
from scipy import stats

from drilldiag.detection.events import EventRules, alarm_stretches
from drilldiag.pipeline.results import Event
from drilldiag.vocabulary import LOCALIZED_TYPES

MISSED = "missed"
NOT_LOCATED = "not located"


@dataclass(frozen=True)
class Incident:
    """One ground-truth incident (docs/contracts.md §2, the truth file)."""

    type: str
    position: int | None
    start_s: float
    end_s: float
    magnitude: float
    magnitude_unit: str

    @classmethod
    def from_dict(cls, d: dict) -> Incident:
        return cls(
            type=d["type"],
            position=d.get("position"),
            start_s=float(d["start_s"]),
            end_s=float(d["end_s"]),
            magnitude=float(d["magnitude"]),
            magnitude_unit=d.get("magnitude_unit", ""),
        )


@dataclass(frozen=True)
class IncidentOutcome:
    """How the diagnosis did on one incident (rules 2-6 of the module docstring)."""

    detected: bool
    delay_s: float | None
    diagnosed_type: str
    type_correct: bool
    located_position: int | None
    position_scored: bool
    position_correct: bool | None
    magnitude_estimate: float | None
    magnitude_abs_error: float | None
    magnitude_rel_error: float | None

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class FalseAlarmCount:
    """False alarms and monitored time of one log (rules 7-8)."""

    false_alarms: int
    monitored_s: float
    alarm_starts_s: tuple[float, ...]

    @property
    def monitored_hours(self) -> float:
        return self.monitored_s / 3600.0

    def to_dict(self) -> dict:
        return {
            "false_alarms": self.false_alarms,
            "monitored_s": self.monitored_s,
            "alarm_starts_s": list(self.alarm_starts_s),
        }

    @classmethod
    def from_dict(cls, d: dict) -> FalseAlarmCount:
        return cls(d["false_alarms"], d["monitored_s"], tuple(d["alarm_starts_s"]))


def grace_period_s(window_detection: int, sample_rate_hz: float, settle_s: float) -> float:
    """Rule 1's grace period: the detection window N_D in seconds plus the settle time."""
    return window_detection / sample_rate_hz + settle_s


def incident_window(incident: Incident, grace_s: float) -> tuple[float, float]:
    """[start_s, end_s + grace_s]: where an event start counts as detecting the incident (rule 1)."""
    return incident.start_s, incident.end_s + grace_s


def score_incident(incident: Incident, events: Sequence[Event], grace_s: float) -> IncidentOutcome:
    """Apply rules 2-6 to one incident; ``events`` in any order."""
    lo, hi = incident_window(incident, grace_s)
    matching = sorted((e for e in events if lo <= e.start_s <= hi), key=lambda e: e.start_s)
    position_scored = incident.position is not None and incident.type in LOCALIZED_TYPES
    if not matching:
        return IncidentOutcome(False, None, MISSED, False, None, position_scored, None, None, None, None)
    first = matching[0]
    located = next((e.position for e in matching if e.position is not None), None)
    same_type = [
        e
        for e in matching
        if e.type == incident.type and e.magnitude is not None and e.magnitude_unit == incident.magnitude_unit
    ]
    estimate = same_type[0].magnitude if same_type else None
    abs_error = None if estimate is None else estimate - incident.magnitude
    rel_error = None if abs_error is None or incident.magnitude == 0 else abs_error / incident.magnitude
    return IncidentOutcome(
        detected=True,
        delay_s=first.start_s - incident.start_s,
        diagnosed_type=first.type,
        type_correct=first.type == incident.type,
        located_position=located,
        position_scored=position_scored,
        position_correct=(located == incident.position) if position_scored else None,
        magnitude_estimate=estimate,
        magnitude_abs_error=abs_error,
        magnitude_rel_error=rel_error,
    )


def inside_any(t: np.ndarray, intervals: Iterable[tuple[float, float]]) -> np.ndarray:
    inside = np.zeros(t.shape, dtype=bool)
    for lo, hi in intervals:
        inside |= (t >= lo) & (t <= hi)
    return inside


def excluded_intervals(
    incidents: Sequence[Incident], grace_s: float, calibration: tuple[float, float] | None
) -> list[tuple[float, float]]:
    """Intervals that are neither false-alarm territory nor monitored time: incident windows and H0 fit."""
    out = [incident_window(i, grace_s) for i in incidents]
    if calibration is not None:
        out.append((float(calibration[0]), float(calibration[1])))
    return out


def monitored_seconds(
    time_s: np.ndarray, monitoring: np.ndarray, excluded: Sequence[tuple[float, float]]
) -> float:
    """Sum of sample periods with monitoring on, outside the excluded intervals (rule 8).

    Each sample stands for the interval up to the next one; the last sample gets the median period.
    """
    t = np.asarray(time_s, dtype=float)
    if t.size == 0:
        return 0.0
    dt = np.diff(t, append=t[-1] + (np.median(np.diff(t)) if t.size > 1 else 0.0))
    keep = np.asarray(monitoring, dtype=bool) & ~inside_any(t, excluded)
    return float(dt[keep].sum())


def count_false_alarms(
    events: Sequence[Event],
    incidents: Sequence[Incident],
    grace_s: float,
    time_s: np.ndarray,
    monitoring: np.ndarray,
    calibration: tuple[float, float] | None,
) -> FalseAlarmCount:
    """Apply rules 7-8 to one log."""
    excluded = excluded_intervals(incidents, grace_s, calibration)
    starts = np.array(sorted(e.start_s for e in events), dtype=float)
    false = starts[~inside_any(starts, excluded)]
    return FalseAlarmCount(
        false_alarms=int(false.size),
        monitored_s=monitored_seconds(time_s, monitoring, excluded),
        alarm_starts_s=tuple(float(s) for s in false),
    )


def rate_with_interval(count: int, hours: float, confidence: float = 0.95) -> tuple[float, float, float]:
    """False alarms per hour with the exact (Garwood) Poisson confidence interval.

    With zero alarms the lower bound is 0 and the upper bound is −ln(α/2)/hours (about 3.7/hours at 95 %).
    """
    if hours <= 0:
        return float("nan"), float("nan"), float("nan")
    alpha = 1.0 - confidence
    lower = 0.0 if count == 0 else stats.chi2.ppf(alpha / 2, 2 * count) / 2
    upper = stats.chi2.ppf(1 - alpha / 2, 2 * count + 2) / 2
    return count / hours, float(lower / hours), float(upper / hours)


def predicted_rate_paper(p_fa: float, sample_rate_hz: float, window: int) -> float:
    """The paper's expected false alarms per hour (Sec. 6): P_FA · f_s · 3600 / N.

    It counts one independent trial per window length; 1e-6 at 10 Hz and N = 150 gives 0.00024 /h.
    """
    return p_fa * sample_rate_hz * 3600.0 / window


def predicted_rate_clustered(p_fa: float, sample_rate_hz: float, extremal_index: float) -> float:
    """Cluster-corrected expected false alarms per hour: θ · P_FA · f_s · 3600.

    Exceedances of g come in clusters of mean length 1/θ (θ the extremal index), and each cluster is one
    alarm; so the alarm rate is θ times the per-sample exceedance rate P_FA · f_s.
    """
    return extremal_index * p_fa * sample_rate_hz * 3600.0


def alarm_starts(time_s: np.ndarray, g: np.ndarray, level: float, rules: EventRules) -> np.ndarray:
    """Indices where the Diagnoser's event builder would open an event if g > level were its alarm.

    The stretches come from drilldiag.detection.events.alarm_stretches with the rules' merge gap and
    confirmation time, as build_events calls it. NaN in g (monitoring off) counts as below the level.
    """
    t = np.asarray(time_s, dtype=float)
    above = np.nan_to_num(np.asarray(g, dtype=float), nan=-np.inf) > level
    stretches = alarm_stretches(above, t, rules.merge_gap_s, rules.confirm_s)
    return np.array([first for first, _ in stretches], dtype=int)


def upcrossings(time_s: np.ndarray, g: np.ndarray, levels: np.ndarray, rules: EventRules) -> np.ndarray:
    """Events a threshold at each level would raise (counted with :func:`alarm_starts`)."""
    return np.array([alarm_starts(time_s, g, h, rules).size for h in np.asarray(levels, dtype=float)])


def detected_at_levels(
    time_s: np.ndarray, g: np.ndarray, window: tuple[float, float], levels: np.ndarray, rules: EventRules
) -> np.ndarray:
    """For each level: would a threshold there start an event inside ``window`` (rule 2)?"""
    t = np.asarray(time_s, dtype=float)
    out = []
    for h in np.asarray(levels, dtype=float):
        starts = t[alarm_starts(t, g, h, rules)]
        out.append(bool(((starts >= window[0]) & (starts <= window[1])).any()))
    return np.array(out, dtype=bool)
