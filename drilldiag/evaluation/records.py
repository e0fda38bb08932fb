"""What one evaluation run produced, as typed records, and the names under which its result file stores them.

A result file (runner.py: ``runs/<key>.json``) holds ``{"key", "run", "result", "seconds"}``; ``result``
is a :class:`TrialResult` as :meth:`TrialResult.to_dict` writes it: ``runs`` keyed by the full run's
name ("t/likelihood", :class:`FullRun`), ``detection`` keyed by the detection variant's name
("t/weibull/N150/1e-06", :class:`DetectionVariant`). This module is the one place that renders and
parses those names; files written before it existed (format 3 of scenarios.RESULT_FORMAT) read as they are.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, NamedTuple

from drilldiag.errors import ConfigError
from drilldiag.evaluation.metrics import FalseAlarmCount, Incident, IncidentOutcome
from drilldiag.pipeline.results import Event
from drilldiag.vocabulary import DETECTORS, ISOLATION_RULES

#: How the false-alarm table names the rows of a full run's own events (beside the statistic's rows).
DIAGNOSER_EVENTS = " (Diagnoser events)"


class FullRun(NamedTuple):
    """A full Diagnoser run of the evaluation: a detector with an isolation rule, stored as "t/likelihood".

    A named pair: it compares and unpacks as the (detector, isolation) pair that the spec held before,
    and a run description stores it as the list ``[detector, isolation]``.
    """

    detector: str
    isolation: str

    @property
    def name(self) -> str:
        return f"{self.detector}/{self.isolation}"

    @property
    def events_variant(self) -> str:
        """The false-alarm table's row of this run's own events: "t/likelihood (Diagnoser events)"."""
        return self.name + DIAGNOSER_EVENTS

    @property
    def file_stem(self) -> str:
        """The name in a file name: "t_likelihood"."""
        return f"{self.detector}_{self.isolation}"

    @classmethod
    def parse(cls, name: str) -> FullRun:
        """From "detector/isolation" or its false-alarm row; a ConfigError names what is allowed."""
        detector, _, isolation = str(name).removesuffix(DIAGNOSER_EVENTS).partition("/")
        if detector not in DETECTORS or isolation not in ISOLATION_RULES:
            raise ConfigError(
                f"full runs are detector/isolation, detector one of {', '.join(DETECTORS)} and isolation "
                f"one of {', '.join(ISOLATION_RULES)}; got {name!r}"
            )
        return cls(detector, isolation)


@dataclass(frozen=True)
class DetectionVariant:
    """A detection variant: a detector's statistic against its threshold (method, N_D, and P_FA for
    Weibull thresholds; None for rate-calibrated ones), stored as "t/weibull/N150/1e-06"."""

    detector: str
    method: str
    window: int
    p_fa: float | None

    @property
    def name(self) -> str:
        """The stored name; P_FA to one significant digit (the record keeps it exactly)."""
        return f"{self.detector}/{self.method}/N{self.window}" + (
            f"/{self.p_fa:.0e}" if self.p_fa is not None else ""
        )


@dataclass(frozen=True)
class DetectionOutcome:
    """Rules 2-3 of metrics.py on one incident (a detection variant has no type, position or magnitude)."""

    detected: bool
    delay_s: float | None


@dataclass(frozen=True)
class RocCounts:
    """Counts at each level of aggregate.ROC_FACTORS × h: alarms outside the incident windows and the
    calibration interval, and per incident whether an alarm starts in its window."""

    h0_upcrossings: tuple[int, ...]
    detected: tuple[tuple[bool, ...], ...]

    def to_dict(self) -> dict:
        return {"h0_upcrossings": list(self.h0_upcrossings), "detected": [list(d) for d in self.detected]}

    @classmethod
    def from_dict(cls, d: dict) -> RocCounts:
        return cls(tuple(d["h0_upcrossings"]), tuple(tuple(h) for h in d["detected"]))


@dataclass(frozen=True)
class DetectionResult:
    """One detection variant scored on one log (trial.score_trace), with its predicted false-alarm rates
    (per hour: the paper's formula and the cluster-corrected one; for rate thresholds both the target)."""

    variant: DetectionVariant
    base: bool
    predicted_paper: float
    predicted_clustered: float
    outcomes: tuple[DetectionOutcome, ...]
    false_alarms: FalseAlarmCount
    extremal_index: float
    roc: RocCounts | None = None

    def to_dict(self) -> dict:
        out = {
            **asdict(self.variant),
            "base": self.base,
            "predicted_paper": self.predicted_paper,
            "predicted_clustered": self.predicted_clustered,
            "outcomes": [asdict(o) for o in self.outcomes],
            "false_alarms": self.false_alarms.to_dict(),
            "extremal_index": self.extremal_index,
        }
        if self.roc is not None:
            out["roc"] = self.roc.to_dict()
        return out

    @classmethod
    def from_dict(cls, d: dict) -> DetectionResult:
        return cls(
            variant=DetectionVariant(d["detector"], d["method"], d["window"], d["p_fa"]),
            base=d["base"],
            predicted_paper=d["predicted_paper"],
            predicted_clustered=d["predicted_clustered"],
            outcomes=tuple(DetectionOutcome(**o) for o in d["outcomes"]),
            false_alarms=FalseAlarmCount.from_dict(d["false_alarms"]),
            extremal_index=d["extremal_index"],
            roc=RocCounts.from_dict(d["roc"]) if "roc" in d else None,
        )


@dataclass(frozen=True)
class FullRunResult:
    """One full Diagnoser run on one log: its events and every metrics rule on them. ``monitored`` and
    ``circulating``: the shares of the pumps-on time with detection on and with the GLRTs on
    (pipeline.account.monitored_fraction), for the blind-time figure; None in result files written
    before them."""

    run: FullRun
    events: tuple[Event, ...]
    outcomes: tuple[IncidentOutcome, ...]
    false_alarms: FalseAlarmCount
    monitored: float | None = None
    circulating: float | None = None

    def to_dict(self) -> dict:
        return {
            "events": [e.to_dict() for e in self.events],
            "outcomes": [o.to_dict() for o in self.outcomes],
            "false_alarms": self.false_alarms.to_dict(),
            **({} if self.monitored is None else {"monitored": self.monitored}),
            **({} if self.circulating is None else {"circulating": self.circulating}),
        }

    @classmethod
    def from_dict(cls, name: str, d: dict) -> FullRunResult:
        return cls(
            run=FullRun.parse(name),
            events=tuple(Event(**e) for e in d["events"]),
            outcomes=tuple(IncidentOutcome(**o) for o in d["outcomes"]),
            false_alarms=FalseAlarmCount.from_dict(d["false_alarms"]),
            monitored=d.get("monitored"),
            circulating=d.get("circulating"),
        )


@dataclass(frozen=True)
class TrialResult:
    """Everything one run scored (trial.py): the truth, the full runs, the detection variants, and notices
    (failed calibrations, a rejected log) that left parts of it out. ``sample_rate_hz`` is None for a
    rejected log."""

    sample_rate_hz: float | None
    truth: tuple[Incident, ...] = ()
    runs: tuple[FullRunResult, ...] = ()
    detection: tuple[DetectionResult, ...] = ()
    notices: tuple[str, ...] = ()

    def base_trace(self, detector: str) -> DetectionResult | None:
        """The base Weibull detection variant of ``detector``: the statistic its full runs alarm on."""
        return next(
            (
                d
                for d in self.detection
                if d.base and d.variant.method == "weibull" and d.variant.detector == detector
            ),
            None,
        )

    def to_dict(self) -> dict:
        return {
            "sample_rate_hz": self.sample_rate_hz,
            "truth": [asdict(i) for i in self.truth],
            "runs": {r.run.name: r.to_dict() for r in self.runs},
            "detection": {d.variant.name: d.to_dict() for d in self.detection},
            "notices": list(self.notices),
        }

    @classmethod
    def from_dict(cls, d: dict) -> TrialResult:
        return cls(
            sample_rate_hz=d["sample_rate_hz"],
            truth=tuple(Incident.from_dict(i) for i in d["truth"]),
            runs=tuple(FullRunResult.from_dict(name, r) for name, r in d["runs"].items()),
            detection=tuple(DetectionResult.from_dict(v) for v in d["detection"].values()),
            notices=tuple(d.get("notices", ())),
        )


@dataclass(frozen=True)
class StoredTrial:
    """A finished run as its result file holds it: the key, the run description (scenarios.py), the
    result, and the seconds it took."""

    key: str
    run: dict[str, Any]
    result: TrialResult
    seconds: float

    @property
    def kind(self) -> str:
        """ "incident", "transient" (one begun inside an operating transient) or "h0" (incident-free)."""
        return self.run["kind"]

    @classmethod
    def from_payload(cls, payload: dict) -> StoredTrial:
        return cls(
            payload["key"], payload["run"], TrialResult.from_dict(payload["result"]), payload["seconds"]
        )
