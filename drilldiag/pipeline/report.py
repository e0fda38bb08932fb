"""Diagnosis output for people and for other tools: the events table and the docs/contracts.md §3 JSON."""

from __future__ import annotations

from dataclasses import asdict

from drilldiag.logs.log import Log
from drilldiag.pipeline.account import monitored_fraction, pumps_off_monitored_fraction
from drilldiag.pipeline.results import Diagnosis, Event
from drilldiag.sensors import SensorFault
from drilldiag.vocabulary import format_clock, format_magnitude, type_label

#: The columns of the events table, as the CLI prints them (and the HTML report repeats them).
EVENT_COLUMNS = ("type", "position", "start", "duration", "magnitude")


def event_cells(e: Event) -> tuple[str, ...]:
    """One event as the CLI prints it, one text per EVENT_COLUMNS: the report shows the very same texts."""
    return (
        type_label(e.type),
        position_cell(e),
        format_clock(e.start_s),
        f"{e.duration_s:.0f} s",
        format_magnitude(e.magnitude, e.magnitude_unit),
    )


def position_cell(e: Event) -> str:
    """The segment, with its confidence when known: "3 (8.4 nats)", the log-likelihood by which it led
    the next segment (docs/method.md, "Localization"); "-" without a position."""
    if e.position is None:
        return "-"
    if e.position_margin_nats is None:
        return str(e.position)
    return f"{e.position} ({e.position_margin_nats:.1f} nats)"


def events_table(events: tuple[Event, ...]) -> str:
    """Plain-text table: type, position, start, duration, magnitude (and, when a reduced sensor layout
    left any, the other types it could not exclude, most likely first)."""
    if not events:
        return "no incident detected"
    alternatives = any(e.alternatives for e in events)
    header = (*EVENT_COLUMNS, *(("or",) if alternatives else ()))
    rows = [
        (*event_cells(e), *((", ".join(map(type_label, e.alternatives)) or "-",) if alternatives else ()))
        for e in events
    ]
    return text_table(header, rows)


def text_table(header: tuple[str, ...], rows: list[tuple[str, ...]]) -> str:
    """Columns padded to their widest cell, a dashed rule under the header."""
    widths = [max(len(r[i]) for r in (header, *rows)) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in (header, *rows)]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def sensor_faults_table(faults: tuple[SensorFault, ...]) -> str:
    """Plain-text table of the flagged sensor stretches (empty when there are none)."""
    if not faults:
        return ""
    rows = [
        (f.channel, f.kind.replace("_", " "), format_clock(f.start_s), f"{f.end_s - f.start_s:.1f} s")
        for f in faults
    ]
    return "sensor faults (not incidents; the notes say what detection did during each):\n" + text_table(
        ("channel", "fault", "start", "duration"), rows
    )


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
        "notices": [*log.notices, *diagnosis.notes, *(f"warning: {w}" for w in diagnosis.warnings)],
        "monitored_fraction": monitored_fraction(diagnosis.rig_state, diagnosis.monitoring),
        **_pumps_off_share(diagnosis),
        "sensor_faults": [f.to_dict() for f in diagnosis.sensor_faults],
    }


def _plain(obj) -> dict:
    return asdict(obj)


def _pumps_off_share(diagnosis: Diagnosis) -> dict:
    """The optional ``pumps_off_monitored_fraction`` (docs/contracts.md §5), for a log whose pumps stop."""
    share = pumps_off_monitored_fraction(diagnosis.rig_state, diagnosis.monitoring)
    return {} if share is None else {"pumps_off_monitored_fraction": share}
