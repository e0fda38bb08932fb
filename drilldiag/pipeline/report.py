"""Diagnosis output for people and for other tools: the events table and the DESIGN §3.3 JSON."""

from __future__ import annotations

from dataclasses import asdict

from drilldiag.logs.log import Log
from drilldiag.pipeline.results import Diagnosis, Event

TYPE_LABELS = {
    "lost_circulation": "lost circulation",
    "washout": "drillstring washout",
    "gas_influx": "gas influx",
    "bit_plugging": "bit plugging",
    "pack_off": "pack-off",
}
UNIT_LABELS = {"lpm": "L/min", "fraction": "of nozzle area", "bar": "bar"}


def format_magnitude(event: Event) -> str:
    if event.magnitude is None:
        return "-"
    if event.magnitude_unit == "fraction":
        return f"{100 * event.magnitude:.0f} % {UNIT_LABELS['fraction']}"
    value = f"{event.magnitude:.0f}" if abs(event.magnitude) >= 100 else f"{event.magnitude:.3g}"
    return f"{value} {UNIT_LABELS.get(event.magnitude_unit, event.magnitude_unit)}"


def format_clock(seconds: float) -> str:
    s = round(seconds)
    return f"{s // 3600:d}:{s // 60 % 60:02d}:{s % 60:02d}"


def events_table(events: tuple[Event, ...]) -> str:
    """Plain-text table: type, position, start, duration, magnitude."""
    if not events:
        return "no incident detected"
    header = ("type", "position", "start", "duration", "magnitude")
    rows = [
        (
            TYPE_LABELS.get(e.type, e.type),
            str(e.position) if e.position is not None else "-",
            format_clock(e.start_s),
            f"{e.duration_s:.0f} s",
            format_magnitude(e),
        )
        for e in events
    ]
    widths = [max(len(r[i]) for r in (header, *rows)) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in (header, *rows)]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def diagnosis_json(diagnosis: Diagnosis, calibration, log: Log) -> dict:
    """DESIGN §3.3: events, settings, thresholds — plus what reproduces the run."""
    return {
        "events": [e.to_dict() for e in diagnosis.events],
        "settings": {
            **diagnosis.settings,
            "calibration": list(calibration.interval),
            "well": calibration.well_name,
            "rig_state": _plain(calibration.rig),
            "reference": _plain(calibration.reference_settings),
        },
        "thresholds": dict(diagnosis.thresholds),
        "log": log.source,
        "notices": list(log.notices),
        "monitored_fraction": float(diagnosis.monitoring.mean()) if len(diagnosis.monitoring) else 0.0,
    }


def _plain(obj) -> dict:
    return asdict(obj)
