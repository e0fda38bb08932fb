"""One log of a fleet run: diagnosed with its library sidecars and scored against its truth file.

Per log (:class:`~drilldiag.library.LibraryEntry`): the well and mapping sidecars; the calibration (H0)
interval from ``NAME.truth.json``, else the automatic one (:mod:`drilldiag.pipeline.auto_interval`, as
``drilldiag diagnose --calibration auto``); the result is the results-contract JSON that
``drilldiag diagnose --json`` writes (docs/contracts.md §3) and one summary row. Where a truth file has
incidents they are scored with the evaluation's rules (:mod:`drilldiag.evaluation.metrics`, rules 1-8):
detections and false alarms. A log that fails gives a row with status ``failed`` and the message; the
caller goes on with the next.
"""

from __future__ import annotations

import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

from drilldiag.errors import DrilldiagError
from drilldiag.evaluation.metrics import Incident, count_false_alarms, grace_period_s, score_incident
from drilldiag.library import LibraryEntry, read_truth, truth_calibration
from drilldiag.logs import read_log
from drilldiag.memory import keep_large_arrays_mapped
from drilldiag.pipeline.auto_interval import choose_calibration_interval
from drilldiag.pipeline.diagnoser import Diagnoser
from drilldiag.pipeline.report import diagnosis_json
from drilldiag.pipeline.results import Diagnosis
from drilldiag.pipeline.settings import DiagnoserSettings
from drilldiag.well import load_well

#: Columns of the summary CSV, in order (blank where they do not apply: no truth file, a failed log).
SUMMARY_COLUMNS = (
    "log",
    "status",
    "events",
    "calibration",
    "incidents",
    "detected",
    "false_alarms",
    "monitored_h",
    "runtime_s",
    "json",
    "error",
)
OK, FAILED = "ok", "failed"


@dataclass(frozen=True)
class BatchSettings:
    """The Diagnoser settings of every log, and the scoring's settle time (metrics rule 1)."""

    diagnoser: DiagnoserSettings = field(default_factory=DiagnoserSettings)
    settle_s: float = 30.0


@dataclass(frozen=True)
class LogResult:
    """What one log gave: its summary row, and its results-contract JSON (None when it failed)."""

    row: dict
    payload: dict | None


def _calibration(entry: LibraryEntry, log, diagnoser: Diagnoser) -> tuple[tuple[float, float], str | None]:
    """The truth file's interval, else the automatic one with its reason."""
    interval = truth_calibration(entry.truth) if entry.truth is not None else None
    if interval is not None:
        return interval, None
    chosen = choose_calibration_interval(log, diagnoser.settings, diagnoser.rig_settings)
    return (chosen.start_s, chosen.end_s), chosen.reason


def _score(entry: LibraryEntry, diagnosis: Diagnosis, interval, settings: BatchSettings, dt: float) -> dict:
    """Detections and false alarms against the truth file's incidents (metrics rules 1-8)."""
    if entry.truth is None:
        return {}
    try:
        incidents = [Incident.from_dict(d) for d in read_truth(entry.truth).get("incidents", [])]
    except (KeyError, TypeError, ValueError) as exc:
        raise DrilldiagError(f"truth file {entry.truth}: malformed incident ({exc!r})") from None
    grace = grace_period_s(settings.diagnoser.window_detection, 1.0 / dt, settings.settle_s)
    detected = sum(score_incident(i, diagnosis.events, grace).detected for i in incidents)
    fa = count_false_alarms(
        diagnosis.events, incidents, grace, diagnosis.time_s, diagnosis.monitoring, interval
    )
    return {
        "incidents": len(incidents),
        "detected": detected,
        "false_alarms": fa.false_alarms,
        "monitored_h": round(fa.monitored_hours, 6),
    }


def _diagnose(entry: LibraryEntry, settings: BatchSettings) -> tuple[dict, dict]:
    well = load_well(entry.well)
    log = read_log(entry.log, mapping=entry.mapping, well=well)
    diagnoser = Diagnoser(well, settings.diagnoser)
    interval, auto_reason = _calibration(entry, log, diagnoser)
    calibration = diagnoser.calibrate(log, interval)
    diagnosis = diagnoser.run(log, calibration)
    payload = diagnosis_json(diagnosis, calibration, log)
    if auto_reason is not None:
        payload["settings"]["calibration_chosen"] = f"auto: {auto_reason}"
    row = {
        "events": len(diagnosis.events),
        "calibration": f"{interval[0]:g}:{interval[1]:g}" + (" (auto)" if auto_reason else " (truth)"),
        **_score(entry, diagnosis, interval, settings, log.sample_period_s),
    }
    return payload, row


def diagnose_entry(entry: LibraryEntry, settings: BatchSettings) -> LogResult:
    """Diagnose and score one log; never raises: a failure is a ``failed`` row with its message."""
    started = time.perf_counter()
    keep_large_arrays_mapped()  # in the worker process: a long log's freed arrays go back whole
    row = dict.fromkeys(SUMMARY_COLUMNS, "")
    row["log"] = str(entry.log)
    try:
        payload, found = _diagnose(entry, settings)
        row.update(found, status=OK)
    except DrilldiagError as exc:
        payload = None
        row.update(status=FAILED, error=str(exc))
    except Exception as exc:  # a bug on one log must not stop the fleet; the row keeps where it was
        payload = None
        where = traceback.extract_tb(exc.__traceback__)[-1]
        place = f"{Path(where.filename).name}:{where.lineno}"
        row.update(status=FAILED, error=f"{type(exc).__name__}: {exc} ({place})")
    row["runtime_s"] = round(time.perf_counter() - started, 3)
    return LogResult(row, payload)


def output_names(entries: list[LibraryEntry], root: Path) -> list[str]:
    """The JSON name of each log: its file name without extension, or, where two logs share one, its
    path under ``root`` with the folders joined by "__" and its extension kept."""
    stems = [e.name for e in entries]
    out = []
    for entry, stem in zip(entries, stems, strict=True):
        if stems.count(stem) == 1:
            out.append(stem)
        else:
            out.append("__".join(entry.log.relative_to(root).parts).replace(".", "_"))
    return out
