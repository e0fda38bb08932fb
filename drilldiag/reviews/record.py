"""What identifies a recorded diagnosis: the log (content hash and name), the well, the settings and the
calibration interval; and its events (docs/contracts.md §3)."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any

from drilldiag.logs.log import Log
from drilldiag.pipeline.results import Diagnosis, Event
from drilldiag.well import WellConfig


def as_utc(moment: datetime | None) -> datetime | None:
    """A time read back from the database, in UTC (SQLite gives naive datetimes; the store writes UTC)."""
    return moment.replace(tzinfo=UTC) if moment is not None and moment.tzinfo is None else moment


def content_hash(data: bytes) -> str:
    """sha256 of a log file's bytes: the same log under any path or upload is the same log."""
    return hashlib.sha256(data).hexdigest()


@dataclass(frozen=True)
class DiagnosisRecord:
    """One diagnosis as the review log keeps it."""

    log_name: str
    log_hash: str
    log_duration_s: float
    well_name: str
    well_file: str
    settings: Mapping[str, Any]
    calibration_s: tuple[float, float]
    events: tuple[Event, ...] = field(default=())

    @property
    def settings_json(self) -> str:
        return json.dumps(dict(self.settings), sort_keys=True)

    @property
    def fingerprint(self) -> str:
        """Same log, well, settings and interval → same fingerprint → the same run row (no duplicate)."""
        identity = [self.log_hash, self.log_name, self.well_name, self.well_file, self.settings_json]
        identity.append([float(x) for x in self.calibration_s])
        return hashlib.sha256(json.dumps(identity).encode()).hexdigest()


def diagnosis_record(
    log: Log,
    log_hash: str,
    log_name: str,
    well: WellConfig,
    settings: Mapping[str, Any],
    calibration_s: tuple[float, float],
    diagnosis: Diagnosis,
) -> DiagnosisRecord:
    """The record of ``diagnosis`` of ``log``, read from the file ``log_name`` whose bytes hash to
    ``log_hash`` (:func:`content_hash`)."""
    t = log.time_s
    return DiagnosisRecord(
        log_name=log_name,
        log_hash=log_hash,
        log_duration_s=float(t[-1] - t[0] + log.sample_period_s) if len(t) else 0.0,
        well_name=well.name,
        well_file=well.source,
        settings=dict(settings),
        calibration_s=(float(calibration_s[0]), float(calibration_s[1])),
        events=tuple(diagnosis.events),
    )
