"""Diagnosis output for people and for other tools: the events table and the docs/contracts.md §3 JSON."""

from __future__ import annotations

from dataclasses import asdict

from drilldiag.logs.log import Log
from drilldiag.pipeline.results import Diagnosis, Event
from drilldiag.vocabulary import format_clock, format_magnitude, type_label


def events_table(events: tuple[Event, ...]) -> str:
    """Plain-text table: type, position, start, duration, magnitude (and, when a reduced sensor layout
    left any, the other types it could not exclude, most likely first)."""
    if not events:
        return "no incident detected"
    alternatives = any(e.alternatives for e in events)
    header = ("type", "position", "start", "duration", "magnitude", *(("or",) if alternatives else ()))
    rows = [
        (
            type_label(e.type),
            str(e.position) if e.position is not None else "-",
            format_clock(e.start_s),
            f"{e.duration_s:.0f} s",
            format_magnitude(e.magnitude, e.magnitude_unit),
            *((", ".join(map(type_label, e.alternatives)) or "-",) if alternatives else ()),
        )
        for e in events
    ]
    widths = [max(len(r[i]) for r in (header, *rows)) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in (header, *rows)]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def diagnosis_json(diagnosis: Diagnosis, calibration, log: Log) -> dict:
    """docs/contracts.md §3: events, settings, thresholds — plus what reproduces the run."""
    return {
        "events": [e.to_dict() for e in diagnosis.events],
        "settings": {
            **diagnosis.settings,
            "calibration": list(calibration.interval),
            "well": calibration.well_name,
            "rig_state": _plain(calibration.rig),
            "reference": _plain(calibration.reference_settings),
            "sensor_layout": calibration.sensor_layout.to_dict(),
        },
        "thresholds": dict(diagnosis.thresholds),
        "log": log.source,
        "notices": list(log.notices),
        "monitored_fraction": float(diagnosis.monitoring.mean()) if len(diagnosis.monitoring) else 0.0,
    }


def _plain(obj) -> dict:
    return asdict(obj)
