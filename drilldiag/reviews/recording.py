"""The review log's writes in SQL: record a diagnosis (its log, run and events, once) and pass reviews on
to overlapping events of the same log's other runs (the rule: drilldiag.reviews.inheritance). Each function
runs inside the caller's transaction."""

from __future__ import annotations

from collections.abc import Sequence
from datetime import UTC, datetime

from sqlalchemy import Connection, and_, insert, select

from drilldiag.reviews import schema
from drilldiag.reviews.inheritance import ReviewedEvent, label_source
from drilldiag.reviews.record import DiagnosisRecord, as_utc

#: The docs/contracts.md §3 event fields kept per event (optional extra fields are not).
EVENT_FIELDS = ("type", "position", "start_s", "end_s", "magnitude", "magnitude_unit")


def record_diagnosis(conn: Connection, record: DiagnosisRecord) -> int:
    log_id = _log_id(conn, record)
    run_id = conn.execute(
        select(schema.runs.c.id).where(schema.runs.c.fingerprint == record.fingerprint)
    ).scalar_one_or_none()
    if run_id is None:
        run_id = conn.execute(
            insert(schema.runs).values(
                fingerprint=record.fingerprint,
                log_id=log_id,
                well_name=record.well_name,
                well_file=record.well_file,
                settings_json=record.settings_json,
                calibration_start_s=record.calibration_s[0],
                calibration_end_s=record.calibration_s[1],
                recorded_at=datetime.now(UTC),
            )
        ).inserted_primary_key[0]
        if record.events:
            conn.execute(
                insert(schema.events),
                [
                    {"run_id": run_id, "event_index": i, **{k: getattr(e, k) for k in EVENT_FIELDS}}
                    for i, e in enumerate(record.events)
                ],
            )
    _inherit_labels(conn, log_id, run_id)
    return run_id


def _log_id(conn: Connection, record: DiagnosisRecord) -> int:
    logs = schema.logs
    found = conn.execute(
        select(logs.c.id).where(and_(logs.c.content_hash == record.log_hash, logs.c.name == record.log_name))
    ).scalar_one_or_none()
    if found is not None:
        return found
    values = {"content_hash": record.log_hash, "name": record.log_name, "duration_s": record.log_duration_s}
    return conn.execute(insert(logs).values(**values)).inserted_primary_key[0]


def pass_label_on(conn: Connection, event_id: int) -> None:
    """The unreviewed events of the log's other runs that overlap the just-reviewed event (same type)
    inherit its review. It is their only source: any earlier review they overlapped was passed on to
    them when it was given, or when they were recorded."""
    e, r, run = schema.events, schema.reviews, schema.runs
    given = conn.execute(
        select(e.c.type, e.c.start_s, e.c.end_s, e.c.run_id, run.c.log_id, r)
        .join(run, run.c.id == e.c.run_id)
        .join(r, r.c.event_id == e.c.id)
        .where(e.c.id == event_id)
    ).one()
    takers = (
        conn.execute(
            select(e.c.id)
            .join(run, run.c.id == e.c.run_id)
            .outerjoin(r, r.c.event_id == e.c.id)
            .where(
                run.c.log_id == given.log_id,
                e.c.run_id != given.run_id,
                e.c.type == given.type,
                e.c.start_s <= given.end_s,
                e.c.end_s >= given.start_s,
                r.c.event_id.is_(None),
            )
        )
        .scalars()
        .all()
    )
    if takers:
        conn.execute(insert(r), [_inherited_review(taker, given, event_id) for taker in takers])


def _inherited_review(event_id: int, given, source_event_id: int) -> dict:
    """The reviews row of ``event_id`` that takes over the review ``given`` of ``source_event_id``."""
    return {
        "event_id": event_id,
        "label": given.label,
        "note": given.note,
        "reviewed_by": given.reviewed_by,
        "reviewed_at": given.reviewed_at,
        "inherited": True,
        "source_event_id": source_event_id,
    }


def _inherit_labels(conn: Connection, log_id: int, run_id: int) -> None:
    """Events of ``run_id`` without a review take the label of an overlapping reviewed event of the same
    type in another run of the same log (drilldiag.reviews.inheritance)."""
    e, r, run = schema.events, schema.reviews, schema.runs
    unreviewed = conn.execute(
        select(e.c.id, e.c.type, e.c.start_s, e.c.end_s)
        .outerjoin(r, r.c.event_id == e.c.id)
        .where(e.c.run_id == run_id, r.c.event_id.is_(None))
    ).all()
    if not unreviewed:
        return
    reviewed_rows = conn.execute(
        select(e.c.id, e.c.type, e.c.start_s, e.c.end_s, r)
        .join(r, r.c.event_id == e.c.id)
        .join(run, run.c.id == e.c.run_id)
        .where(run.c.log_id == log_id, e.c.run_id != run_id, r.c.inherited.is_(False))
    ).all()
    by_id = {row.id: row for row in reviewed_rows}
    reviewed: Sequence[ReviewedEvent] = [
        ReviewedEvent(row.id, row.type, row.start_s, row.end_s, as_utc(row.reviewed_at))
        for row in reviewed_rows
    ]
    inherited = []
    for event in unreviewed:
        source = label_source(event.type, event.start_s, event.end_s, reviewed)
        if source is None:
            continue
        inherited.append(_inherited_review(event.id, by_id[source.event_id], source.event_id))
    if inherited:
        conn.execute(insert(r), inherited)
